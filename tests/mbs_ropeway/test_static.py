"""Static equilibria of the Exudyn model against exact string solutions."""

from __future__ import annotations

import math

import exudyn as exu
import numpy as np
import pytest
from sheave_cases import SHEAVE_TOP, SHEAVE_X, exact_force, one_sheave

from mbs_ropeway import geometry, signals
from mbs_ropeway.model import simulate, solve_static
from mbs_ropeway.static import equilibrate
from mbs_ropeway.system import build
from ropeway_spec.errors import ScenarioError, SolverError
from ropeway_spec.scenario import load_scenario
from validation.exact import rocker_moment, self_weight, string_static

G = 9.81


def _at(result, x):
    return float(result.w[np.argmin(np.abs(result.x - x))])


@pytest.mark.parametrize("anchor", ["counterweight", "fixed"])
def test_self_weight_sag_is_the_string_parabola(anchor):
    # Bare rope under its own weight (0.4 m mid-span sag). The elastic rope and
    # the constant-tension string differ by terms of order w'^2 ~ 3e-4;
    # 0.1 % of the sag leaves room for that and nothing else.
    s = load_scenario("bare-string", ["cabin.load=none", f"rope.right_anchor={anchor}"])
    st = solve_static(s)
    exact = self_weight(st.x, s.rope.span, s.rope.tension, s.rope.mass_per_length, G)
    assert st.max_sag == pytest.approx(-exact.min(), rel=1e-3)
    assert np.max(np.abs(st.w - exact)) < 1e-3 * -exact.min()


def test_fixed_anchor_pretension_reaches_the_scenario_tension():
    # Level 1 has a fixed right anchor: sag, sheaves and cabin raise the
    # tension of a rope pretensioned by -S/EA alone. The corrected reference
    # strain sets the mean of the two anchors' horizontal tensions to S within
    # mbs.pretension_rtol = 1e-5 (the README's claim). The two ends differ
    # physically by the sheaves' horizontal loads (1.7e-4 S here, see the next
    # test), so each end is within half of that, 0.9e-4 (the README's claim).
    s = load_scenario("level1")
    st = solve_static(s)
    assert st.solver["pretension_corrections"] >= 1
    left, right = (st.extra[f"horizontal_tension_{side}_N"] for side in ("left", "right"))
    assert 0.5 * (left + right) == pytest.approx(s.rope.tension, rel=1e-5)
    for value in (left, right):
        assert value == pytest.approx(s.rope.tension, rel=0.9e-4)
    assert st.extra["reference_axial_strain"] != pytest.approx(-s.rope.tension / s.rope.axial_stiffness, rel=1e-4)


def test_fixed_anchor_tensions_differ_by_the_kinks_over_the_sheaves():
    # Without a cabin the only horizontal loads on the rope are the sheaves'.
    # Over a frictionless sheave the rope's tension T is continuous, so the
    # horizontal tension changes by T (cos a_right - cos a_left), a_left and
    # a_right the rope's angles on either side of the kink (read off the two
    # nodes of each hinge): right minus left anchor is the sum over sheaves
    # (2.3 N here, 1.2e-5 S; to 2 %). Both ends then meet the 1e-5 claim.
    s = load_scenario("level1", ["cabin.load=none"])
    system = build(s)
    equilibrate(system)
    forces = signals.anchor_forces(system)
    left, right = forces["horizontal_tension_left_N"], forces["horizontal_tension_right_N"]
    _, moved = geometry.mesh(s)
    jump = 0.0
    for i in sorted(moved):
        cosines = []
        for node in (
            system.rope.nodes[system.rope.element_nodes[i - 1, 1]],
            system.rope.nodes[system.rope.element_nodes[i, 0]],
        ):
            slope = np.asarray(system.mbs.GetNodeOutput(node, exu.OutputVariableType.Coordinates))[2:] + [1.0, 0.0]
            cosines.append(slope[0] / np.hypot(*slope))
        tension = 0.5 * (left + right) / np.mean(cosines)
        jump += tension * (cosines[1] - cosines[0])
    assert right - left == pytest.approx(jump, rel=0.02)
    for value in (left, right):
        assert value == pytest.approx(s.rope.tension, rel=1e-5)


@pytest.mark.parametrize("mass, seed_value", [(400.0, 0.35), (800.0, 0.6)])
def test_level1_static_deflection_matches_string_with_penalty_supports(mass, seed_value):
    # Seed level 1: the cabin at 25 m between the left anchor and the sheaves.
    # Against the string with the same tension and the same point-penalty
    # supports, 1 % (the bound; 100 elements reach 0.35-0.45 %, the
    # error is the C1 elements' smearing of the rope's kink under the cabin).
    s = load_scenario("level1", [f"cabin.mass={mass}"])
    st = solve_static(s)
    springs = [(x, y, s.support.contact_stiffness) for x, y in zip(s.support.sheave_x, s.support.sheave_top)]
    w, forces = string_static(
        st.x, s.rope.span, s.rope.tension, s.rope.mass_per_length, G, springs=springs, loads=[(25.0, mass * G)]
    )
    assert _at(st, 25.0) == pytest.approx(float(w[np.argmin(np.abs(st.x - 25.0))]), rel=1e-2)
    assert np.max(np.abs(st.w - w)) < 1e-2 * np.max(np.abs(w))
    np.testing.assert_allclose(st.sheave_forces, forces, rtol=1e-2)
    assert -_at(st, 25.0) == pytest.approx(seed_value, rel=0.03)  # the seed reports "about" these
    assert st.cabin_force == pytest.approx(mass * G, rel=1e-9)


@pytest.mark.parametrize("stiffness", [1.0e6, 1.0e7])
def test_contact_stiffness_is_calibrated_to_a_point_contact(stiffness):
    # One fixed sheave lifting a bare rope: force over penetration must be the
    # scenario's point stiffness. Exudyn's stiffness is per segment and two
    # segments meet at the hinge node on the sheave, so sheaves.CONTACT_SHARE
    # = 2 halves it. The hinge node sits on the sheave top (mbs.material_mesh:
    # 6 um beside it; 1.4 mm on the earlier mesh) and each straight segment
    # leaving it at the half kink angle a = F / (2 S) dips into the circle by
    # p cos a + r (1 - cos a): the circle's own geometry, 0.7 % of the 5.5 mm
    # at 1e6 N/m and 4.5 % of the 0.55 mm at 1e7. Tolerance 1 % on that penetration.
    s = one_sheave(stiffness)
    st = solve_static(s)
    top_penetration = SHEAVE_TOP - _at(st, SHEAVE_X)
    assert top_penetration > 0
    half_kink = st.sheave_forces[0] / (2 * s.rope.tension)
    penetration = top_penetration * math.cos(half_kink) + 0.25 * (1 - math.cos(half_kink))
    assert st.sheave_forces[0] / penetration == pytest.approx(stiffness, rel=1e-2)
    assert st.sheave_forces[0] == pytest.approx(exact_force(s, stiffness), rel=5e-3)


def test_rocker_moment_balance_and_joint_force():
    # Level 3 with the cabin at 25 m (the rocker turns CCW): the moment of the
    # vertical sheave forces and the rocker's weight about the pivot vanishes
    # to 0.2 % of a F (5 m x 2.7 kN; measured 0.11 %): the contact forces
    # act normal to the rope's segments, so they also have horizontal parts
    # F x slope (~37 N) at the sheave tops 0.55 m above the pivot, which the
    # vertical-force balance leaves out. The revolute joint carries both
    # sheave forces plus the weight; 0.1 % for the same tilt.
    s = load_scenario("level3")
    st = solve_static(s)
    p = s.support
    total = p.body_mass + 2 * p.sheave_mass
    moment = rocker_moment(st.sheave_forces, st.sheave_points, p.pivot, st.rocker_angle, p.axle_height, total, G)
    assert abs(moment) < 2e-3 * p.half_spacing * st.sheave_forces.mean()
    assert st.rocker_angle > 0
    assert -st.extra["rocker_joint_force_y_N"] == pytest.approx(st.sheave_forces.sum() + total * G, rel=1e-3)


def test_static_state_is_where_the_run_starts():
    # Exudyn's static solver returns constraint forces with the opposite sign
    # of its dynamic solver (signals.STATIC_SIGN); at t = 0 the run must report
    # the static cabin force, anchor tension and sheave forces (to 1e-6).
    s = load_scenario("level1", ["simulation.duration=0.004"])
    run = simulate(s)
    st = run.static
    assert run.cabin_force[0] == pytest.approx(st.cabin_force, rel=1e-6)
    assert run.extra["anchor_tension_left_N"][0] == pytest.approx(st.extra["anchor_tension_left_N"], rel=1e-6)
    np.testing.assert_allclose(run.sheave_forces[0], st.sheave_forces, rtol=1e-6)
    assert run.rope_w_at_cabin[0] == pytest.approx(_at(st, 25.0), abs=1e-9)


def test_rope_started_below_a_sheave_is_refused(monkeypatch):
    # Started 0.3 m below the sheave tops (below the circles, R = 0.25 m) the
    # contact is inactive and Newton converges with the rope under the
    # sheaves: a wrong equilibrium that must be refused, not returned.
    monkeypatch.setattr(geometry, "START_PENETRATION", 0.3)
    with pytest.raises(SolverError, match="inside or below sheave"):
        solve_static(load_scenario("level1"))


@pytest.mark.parametrize(
    "overrides",
    [
        ["support.pivot=[55.0, -5.0]"],
        ["support.body_mass=1e6", "support.axle_height=2.0"],
    ],
)
def test_rocker_without_stable_equilibrium_is_a_scenario_error(overrides):
    with pytest.raises(ScenarioError, match="support.axle_height") as info:
        solve_static(load_scenario("reference", overrides))
    assert "\n" not in str(info.value)


def test_rocker_stiffness_sign_follows_the_weight():
    # The locked-angle check: the rope holds the reference rocker with
    # K ~ 2e6 N m/rad; raising the centre of mass by d with mass M lowers K by
    # about M g d (inverted pendulum). 5 %: the rope's share changes a little
    # with the heavier rocker's angle.
    from mbs_ropeway import integrators, static
    from mbs_ropeway.system import build

    def stiffness(overrides):
        s = load_scenario("reference", overrides)
        system = build(s)
        static.equilibrate(system)
        angle, _ = signals.support_state(system)
        return static.rocker_stiffness(system, integrators.static_settings(s.mbs), angle)

    light, heavy = stiffness([]), stiffness(["support.body_mass=1e5", "support.axle_height=1.0"])
    assert light > 0 and heavy > 0
    drop = (1e5 + 80.0) * G * 1.0 - 230.0 * G * 0.3
    assert light - heavy == pytest.approx(drop, rel=0.05)


def test_sprung_sheaves_against_the_exact_string_on_series_springs():
    # Level 1 with the sheaves on springs of 2e5 N/m (five times softer than the contact), tops at
    # support.sheave_top with no rope load: each support is the contact in series with the sheave's
    # spring, k = 1 / (1/k_c + 1/k_s), at the unloaded top. Held to the report's static tolerances
    # (tolerances.STATIC_REL of the larger |w|, FORCE_REL of each sheave's load).
    from validation import tolerances

    k_s = 2e5
    s = load_scenario("level1", ["support.type=sprung", f"support.spring_stiffness={k_s}"])
    st = solve_static(s)
    k = 1.0 / (1.0 / s.support.contact_stiffness + 1.0 / k_s)
    springs = [(x, y, k) for x, y in zip(s.support.sheave_x, s.support.sheave_top)]
    w, forces = string_static(
        st.x, s.rope.span, s.rope.tension, s.rope.mass_per_length, G, springs=springs, loads=[(25.0, s.cabin.mass * G)]
    )
    print(f"w error {np.max(np.abs(st.w - w)) / np.max(np.abs(w)):.2e}, forces {st.sheave_forces} vs {forces}")
    assert np.max(np.abs(st.w - w)) < tolerances.STATIC_REL * np.max(np.abs(w))
    np.testing.assert_allclose(st.sheave_forces, forces, rtol=tolerances.FORCE_REL)
    assert np.min(forces) / k_s > 5e-3  # the springs are visibly compressed (9 mm and 18 mm)
