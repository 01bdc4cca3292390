"""Reading physical quantities off an Exudyn system (current state or sensors)."""

from __future__ import annotations

import exudyn as exu
import numpy as np

from mbs_ropeway import geometry, rope as rope_module
from mbs_ropeway.model import System

OVT = exu.OutputVariableType
#: Exudyn 1.13.6's static solver returns constraint forces (Lagrange
#: multipliers) with the opposite sign of its dynamic solver; values read
#: after a static solve are multiplied by this to the dynamic convention
#: (tests/mbs_ropeway/test_static.py holds static against t = 0 of a run).
STATIC_SIGN = -1.0


def element_ends(system: System) -> tuple[np.ndarray, np.ndarray]:
    """Absolute [x, y, x', y'] of every element's two nodes now (rope.element_ends)."""
    q = np.array([system.mbs.GetNodeOutput(n, OVT.Coordinates) for n in system.rope.nodes])
    return rope_module.element_ends(q, system.rope)


def sheave_forces(system: System) -> np.ndarray:
    """Force of each sheave on the rope now, N (up, >= 0): the sum of -f_n
    over every segment of every contact of that sheave."""
    return np.array([
        sum(-float(np.sum(np.asarray(system.mbs.GetObjectOutput(c, OVT.ForceLocal))[1::2])) for c, _, _ in contacts)
        for contacts in system.supports.contacts
    ])


def support_state(system: System) -> tuple[float, np.ndarray]:
    """Rocker angle (rad, 0 without a rocker) and the sheave centres now, m."""
    support, items = system.scenario.support, system.supports
    q = [np.asarray(system.mbs.GetNodeOutput(n, OVT.Coordinates)) for n in items.body_nodes]
    if support.type == "rocker":
        return float(q[0][2]), geometry.sheave_centres(support, angle=float(q[0][2]))
    if support.type == "sprung":
        return 0.0, geometry.sheave_centres(support, lift=np.array([c[1] for c in q]))
    return 0.0, geometry.sheave_centres(support)


def anchor_forces(system: System) -> dict[str, float]:
    """Horizontal tension and anchor tensions after a static solve, N."""
    rope = system.scenario.rope
    force = {k: STATIC_SIGN * float(system.mbs.GetObjectOutput(o, OVT.Force))
             for k, o in system.rope.anchor_constraints.items()}
    return anchor_summary(force, rope.tension)


def anchor_summary(force: dict, tension: float) -> dict:
    """Tensions from the anchor constraint forces (dynamic-solver sign);
    works on scalars and arrays."""
    right_x = -force["right_x"] if "right_x" in force else tension
    return {
        "horizontal_tension_left_N": force["left_x"],
        "horizontal_tension_right_N": right_x,
        "anchor_tension_left_N": np.hypot(force["left_x"], force["left_y"]),
        "anchor_tension_right_N": np.hypot(right_x, force["right_y"]),
    }


def cabin_force(joint_force: np.ndarray) -> np.ndarray:
    """Cabin's force on the rope, N, down positive, from the sliding joint's
    force vector (dynamic-solver sign)."""
    return np.asarray(joint_force)[..., 1]
