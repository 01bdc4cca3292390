"""The three cabin load models hold together where physics says they must."""

from __future__ import annotations

import numpy as np
import pytest

from mbs_ropeway.model import simulate
from ropeway_spec.scenario import load_scenario

G = 9.81
RUN = ["cabin.position=20", "simulation.duration=0.6"]


def _run(load, *extra):
    return simulate(load_scenario("level1", [*RUN, f"cabin.load={load}", *extra]))


def test_oscillator_hangs_m_g_over_k_below_and_its_force_is_the_spring():
    # At t = 0 the sprung mass rests m g / k_R = 3.9 mm below the rope point;
    # its force on the rope is the spring's, k_R (y_rope - y_cabin), to 1 %
    # (the 1 g carriage's inertia is the rest). The spring alone: with mbs.kink_compliance it is in
    # series with the mesh's missing point compliance (tests/mbs_ropeway/test_kink.py).
    s = load_scenario("level1", [*RUN, "mbs.kink_compliance=false"])
    run = simulate(s)
    k = s.cabin.suspension_stiffness
    assert run.rope_w_at_cabin[0] - run.cabin_y[0] == pytest.approx(s.cabin.mass * G / k, rel=1e-6)
    spring = k * (run.rope_w_at_cabin - run.cabin_y)
    assert np.max(np.abs(run.cabin_force - spring)) < 1e-2 * np.max(spring)


def test_inertia_makes_the_difference_between_force_and_mass():
    # Same weight, same start: the "mass" model's force on the rope departs
    # from m g by m times the rope point's vertical acceleration, which the
    # "force" model lacks; both share the static start exactly.
    force, mass = _run("force"), _run("mass")
    assert force.rope_w_at_cabin[0] == pytest.approx(mass.rope_w_at_cabin[0], abs=1e-12)
    assert np.max(np.abs(force.cabin_force - 400 * G)) < 1e-3 * 400 * G
    assert np.max(np.abs(mass.cabin_force - 400 * G)) > 1e-2 * 400 * G
