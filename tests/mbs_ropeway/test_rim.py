"""The sheave's lining as a spring between a light rim and the axle (mbs.rim_factor)."""

from __future__ import annotations

import numpy as np
import pytest
from free_vibration import contact_decay
from sheave_cases import exact_force, one_sheave

from mbs_ropeway.model import simulate, solve_static
from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import load_scenario

RIM = "mbs.rim_factor=100"


@pytest.mark.parametrize("stiffness", [1.0e6, 1.0e7])
def test_a_rim_on_its_spring_is_the_lining_point_stiffness(stiffness):
    # One fixed sheave lifting a bare rope, the lining on the rim's spring: the sheave's force
    # against the exact string on a point spring of the lining's stiffness. The spring in series with
    # the two stiff segments that touch at the hinge is the lining's stiffness exactly; what is left
    # is the circle's own geometry, as without the rim (0.1-0.5 % of the penetration, a few 1e-4 of
    # the force). Tolerance 5e-3 of the force, the one of the test without a rim.
    s = one_sheave(stiffness, (RIM,))
    st = solve_static(s)
    exact = exact_force(s, stiffness)
    print(f"k {stiffness:g}: force {st.sheave_forces[0]:.3f} N, exact {exact:.3f} N")
    assert st.sheave_forces[0] == pytest.approx(exact, rel=5e-3)


@pytest.mark.parametrize("name", ["reference", "level1", "level2", "battery4", "battery8-hold-down", "towers2"])
def test_the_rims_leave_the_builtins_statics(name):
    # Every kind of sheave with and without rims (the rocker, fixed sheaves, sprung ones, batteries,
    # hold-down rollers, two towers): the same static sheave forces and beam angles (measured within
    # 3.4e-6 .. 2.1e-5 of each force and 3.1e-5 of the largest angle); tolerance 1e-3 of each.
    plain, rims = (solve_static(load_scenario(name, extra)) for extra in ([], [RIM]))
    np.testing.assert_allclose(rims.sheave_forces, plain.sheave_forces, rtol=1e-3)
    largest = max(float(np.max(np.abs(plain.beam_angles), initial=0.0)), 1e-12)
    np.testing.assert_allclose(rims.beam_angles, plain.beam_angles, rtol=0.0, atol=1e-3 * largest)


def test_the_rims_dashpots_give_the_exact_decay():
    # The contact's dashpot on the rim's spring (its damping compensated for the stiff contact in
    # series): the free vibration on two fixed sheaves against the exact damped string, measured decay
    # +0.40 % and frequency +0.26 % (without rims +0.38 % and +0.26 %; uncompensated -0.82 %), the
    # tolerances of the test without rims (1 % decay, 0.5 % frequency).
    f, sigma, f_exact, sigma_exact = contact_decay(simulate, [RIM])
    print(f"f {f:.5f} Hz (exact {f_exact:.5f}), decay {sigma:.5f} 1/s (exact {sigma_exact:.5f})")
    assert abs(sigma / sigma_exact - 1) < 0.01
    assert abs(f / f_exact - 1) < 0.005


@pytest.mark.parametrize("value", ["1.0", "-3", "0.5"])
def test_a_rim_factor_below_two_is_refused(value):
    with pytest.raises(ScenarioError, match=r"mbs\.rim_factor"):
        load_scenario("reference", [f"mbs.rim_factor={value}"])


@pytest.mark.parametrize(
    "overrides",
    [
        # stiff at once, Newton fails from the start shape; the stepped stiffening solves it
        ["mbs.tower_element_length=0.25", "mbs.tower_zone=5", "mbs.contact_range=0.5"],
        # solves at once; the stepped stiffening would fail (a re-solve from an equilibrium)
        ["rope.right_anchor=fixed"],
    ],
    ids=["coarse-mesh", "fixed-anchor"],
)
def test_the_line_with_rims_finds_the_statics_without_them(overrides):
    # The line's static roller forces and beam angles with rims (mbs.rim_factor = 100, its own setting)
    # against the same line without: measured within 2.2e-4 (0.25 m mesh) and 5.7e-4 (fixed anchor) of
    # each force and 3.9e-5 / 1.5e-4 of the largest angle (the rims' 1 % series compliance where one
    # segment bears, and the rims' weight on the beams' ends); tolerance 1e-3 of each.
    rims, plain = (solve_static(load_scenario("line", [*overrides, *extra])) for extra in ([], ["mbs.rim_factor=0"]))
    np.testing.assert_allclose(rims.sheave_forces, plain.sheave_forces, rtol=1e-3)
    angles = np.max(np.abs(plain.beam_angles))
    np.testing.assert_allclose(rims.beam_angles, plain.beam_angles, atol=1e-3 * angles)
