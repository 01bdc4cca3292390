"""How the multibody rollers push the rope on the built-in line: along the line from each roller's centre to
the nearest point of each contact segment, which is the rope's normal only where the hinge node sits on the
point the rope really touches (mbs.settle_hinges, mbs_ropeway.static.settle)."""

import exudyn as exu
import numpy as np
import pytest

from mbs_ropeway import signals
from mbs_ropeway.static import SETTLE_RTOL, equilibrate, settle
from mbs_ropeway.system import build
from ropeway_spec.scenario import load_scenario

OVT = exu.OutputVariableType


def _pushes(system, tower: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per roller of ``tower``: its push on the rope (N, [x, y]) along centre -> nearest segment point, the same
    with each segment's own normal, and how far (m, along the rope) its touching point lies right of its hinge."""
    first, second = signals.element_ends(system)
    x_ref, items = system.rope.x_ref, system.towers[tower]
    _, centres = signals.tower_state(system, tower)
    radial, normal, offset = [], [], []
    for centre, contacts in zip(centres, items.contacts):
        f_radial, f_normal, beside = np.zeros(2), np.zeros(2), 0.0
        for contact, _, element in contacts:
            force = -float(np.sum(np.asarray(system.mbs.GetObjectOutput(contact, OVT.ForceLocal))[1::2]))
            if force == 0.0:
                continue
            p0, seg = first[element, :2], second[element, :2] - first[element, :2]
            rho = float(np.clip(np.dot(seg, centre[:2] - p0) / np.dot(seg, seg), 0.0, 1.0))
            out = p0 + rho * seg - centre[:2]
            f_radial += force * out / np.linalg.norm(out)
            f_normal += force * np.array([-seg[1], seg[0]]) / np.linalg.norm(seg)
            length = x_ref[element + 1] - x_ref[element]
            beside += rho * length if rho < 0.5 else -(1.0 - rho) * length  # the element right or left of the hinge
        radial.append(f_radial)
        normal.append(f_normal)
        offset.append(beside)
    return np.array(radial), np.array(normal), np.array(offset)


def _joint_balance(system, tower: int, radial: np.ndarray) -> None:
    """The tower's pivot carries exactly the sum of the centre-to-nearest-point pushes and the tower's weight."""
    s = system.scenario
    joint = signals.STATIC_SIGN * np.asarray(system.mbs.GetObjectOutput(system.towers[tower].joint, OVT.Force))
    weight = s.simulation.gravity * (sum(lv.mass * 2**k for k, lv in enumerate(s.towers[tower].level)))
    weight += s.simulation.gravity * s.towers[tower].sheave_mass * len(radial)
    np.testing.assert_allclose(-radial.sum(axis=0), joint[:2] + [0.0, weight], rtol=1e-9, atol=1e-6)


#: The line before its rims (0.25 m at the towers, contacts within 0.5 m, no rims), and as built.
EARLIER = ["mbs.rim_factor=0", "mbs.tower_element_length=0.25", "mbs.tower_zone=5", "mbs.contact_range=0.5"]


@pytest.mark.parametrize("overrides, feet", [(EARLIER, 3e-4), ([], 2 * SETTLE_RTOL * 0.25)], ids=["earlier", "rims"])
def test_the_settled_line_rollers_push_normal_to_the_rope(overrides, feet):
    # Settled (two more solves, mbs_ropeway.static.settle) every hinge lies within 0.10 mm of the foot of its
    # roller's centre on the rope (the segments' bisector, the settling's own measure, bound 1e-3 of the
    # radius; the sum of both segments' feet, earlier line: 0.06-0.21 mm, bound 0.3 mm; with the rims'
    # stiff contacts 0.12-0.31 mm, bound twice the settling's). Within the half kink times the radius
    # (1.3-1.6 mm here) the centre's foot lies inside both segments meeting at the hinge, each pushed along its
    # own normal: every roller's push is its segments' normal pushes to 6e-14 rad (unsettled: 34-40 mrad), each
    # tower's horizontal push to 5e-14 (earlier line: pivots 2960.5, 2391.0, 1598.2 N; the stepped exact
    # polygon with the cabins' normal pushes steps H by 2954, 2389, 1605 N over the towers' rollers).
    s = load_scenario("line", overrides)
    system, info = settle(s)
    assert info["hinge_passes"] == 2 and info["hinge_offset_max_m"] < 1e-3 * s.towers[0].sheave_radius
    for tower in range(len(s.towers)):
        radial, normal, offset = _pushes(system, tower)
        _joint_balance(system, tower, radial)
        assert abs(radial[:, 0].sum() / normal[:, 0].sum() - 1.0) < 1e-9
        cross = radial[:, 0] * normal[:, 1] - radial[:, 1] * normal[:, 0]
        lean = np.abs(np.arctan2(cross, np.sum(radial * normal, axis=1)))
        assert np.max(lean) < 1e-9, lean
        assert np.max(np.abs(offset)) < feet, offset


def test_unsettled_the_line_rollers_push_from_their_centres_not_normal_to_the_rope():
    # The control (mbs.settle_hinges = false, one solve from the start string): the settled hinges lie up to
    # 42 mm left of their rollers' touching points (one 4 mm right; the beams turned apart from their common
    # start angle, the rope stretched by its tension's changes): there the left segment's nearest point is
    # the hinge node and its push leans downhill of the rope's normal. The pivots' horizontal forces are then
    # 12-21 % more than the segments' normal pushes (3315, 2680, 1928 N against 2945, 2368, 1590 N): the
    # rope's horizontal tension steps across each tower as over rollers with friction.
    s = load_scenario("line", ["mbs.settle_hinges=false", *EARLIER])
    system = build(s)
    equilibrate(system)
    for tower in range(len(s.towers)):
        radial, normal, offset = _pushes(system, tower)
        _joint_balance(system, tower, radial)
        excess = radial[:, 0].sum() / normal[:, 0].sum() - 1.0
        assert 0.08 < excess < 0.25, excess
        assert np.all(offset > -0.006) and 0.02 < offset.max() < 0.05, offset
