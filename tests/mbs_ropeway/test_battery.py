"""The roller battery in the multibody model: the exact string with every beam in moment balance,
and the one-level battery gives the rocker's numbers."""

import numpy as np
import pytest
from battery_cases import POSITIONS, battery, exact_battery, one_level

from mbs_ropeway.model import simulate, solve_static
from ropeway_spec.scenario import load_scenario


@pytest.mark.parametrize("rollers", [4, 8])
@pytest.mark.parametrize("position", POSITIONS)
def test_battery_statics_against_the_exact_string_polygon(rollers, position):
    # Measured (battery4's 400 elements, circle contact, EI = 100 N m^2, the material mesh, against the exact
    # string with the rope's push normal to it, as battery4's galerkin.roller_push): beam angles within
    # 0.71 % of the largest beam angle, roller forces within 0.63 % of each roller's own (the vertical push:
    # 0.85 % and 1.3 %); the contact point slides round the circle by R times the rope's kink.
    s = battery(rollers, position)
    angles, forces, tops = exact_battery(s)
    st = solve_static(s)
    assert st.sheave_forces.shape == (rollers,) and st.beam_angles.shape == (rollers - 1,)
    scale = np.abs(angles).max()
    np.testing.assert_allclose(st.beam_angles, angles, atol=0.015 * scale, rtol=0)
    np.testing.assert_allclose(st.sheave_forces, forces, rtol=0.012)
    np.testing.assert_allclose(st.sheave_points, tops, atol=1e-3)
    assert st.rocker_angle == st.beam_angles[0]


ROCKER = ["simulation.duration=0.3", "cabin.position=45", "support.pivot_damping=500"]


def test_one_level_battery_gives_the_rocker_s_numbers():
    # The same rigid body, joint, loads and contacts built by the battery code: measured equal to
    # rounding (statics 1e-15 rad, the run's signals within 1e-12 of their peaks); tolerance 1e-9.
    rocker = load_scenario("reference", ROCKER)
    a, b = simulate(rocker), simulate(one_level(rocker))
    assert abs(a.static.rocker_angle - b.static.rocker_angle) < 1e-9 * abs(a.static.rocker_angle)
    np.testing.assert_allclose(b.static.sheave_forces, a.static.sheave_forces, rtol=1e-9)
    assert list(b.static.beam_angles) == [b.static.rocker_angle]
    for name in ("rocker_angle", "sheave_forces", "cabin_y", "rope_w_at_cabin", "probe_w"):
        ref = getattr(a, name)
        np.testing.assert_allclose(getattr(b, name), ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    np.testing.assert_array_equal(b.beam_angles[:, 0], b.rocker_angle)


def test_battery_run_keeps_every_beam_and_roller():
    r = simulate(load_scenario("battery4", ["simulation.duration=0.1", "cabin.position=48"]))
    assert r.sheave_forces.shape == (len(r.t), 4) and r.beam_angles.shape == (len(r.t), 3)
    np.testing.assert_allclose(r.beam_angles[0], r.static.beam_angles, atol=1e-6)
