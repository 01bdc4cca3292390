"""The carriage's limiting case: on a rigid straight rope inclined at the cable
way's alpha, with no tower, both formulations reproduce the cable-way cabin
(cableway.ode, w0 R = cabin.speed) within 0.5 % of each signal's peak."""

from __future__ import annotations

import math

import numpy as np
import pytest

import galerkin.model
import mbs_ropeway.model
from cableway import limit, ode

#: Long enough for the first swing and bearing peaks after the drive's step (the report runs 8 s).
DURATION = 4.0


@pytest.mark.parametrize("family", [galerkin.model, mbs_ropeway.model], ids=["galerkin", "mbs"])
def test_rigid_inclined_rope_carriage_is_the_cable_way(family):
    scenario = limit.rigid_scenario(duration=DURATION)
    assert math.isclose(math.degrees(math.atan(scenario.rope.chord_slope)), limit.ALPHA)
    reference = ode.simulate(limit.cableway_of(scenario))
    pairs = limit.signal_pairs(scenario, family.simulate(scenario), reference)
    errors = limit.peak_errors(pairs)
    assert set(errors) == set(limit.SIGNALS)
    assert max(errors.values()) < limit.TOLERANCE, errors
    # the case is not trivial: the cabin swings and the bearing moves
    assert np.max(np.abs(pairs["swing angle"][1])) > 0.1
    assert np.ptp(pairs["bearing deflection"][1]) > 0.01


def test_the_cable_way_gets_the_carriage_s_parameters():
    scenario = limit.rigid_scenario()
    cw, cabin = limit.cableway_of(scenario), scenario.cabin
    assert (cw.m1, cw.m2, cw.m3, cw.I3) == (cabin.trolley_mass, cabin.bearing_mass, cabin.mass, cabin.cabin_inertia)
    assert (cw.cf, cw.d, cw.Dbeta, cw.cs) == (
        cabin.bearing_stiffness,
        cabin.bearing_damping,
        cabin.swing_damping,
        cabin.towing_stiffness,
    )
    assert math.isclose(cw.drum_speed, cabin.speed) and math.isclose(cw.alpha, limit.ALPHA)
    assert (cw.l, cw.r, cw.duration) == (cabin.hanger_length, cabin.bearing_offset, scenario.simulation.duration)
    assert scenario.support.type == "none" and scenario.rope.damping == 0.0
