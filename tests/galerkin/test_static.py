"""Static equilibrium of the Galerkin model against the exact string solutions."""

import math

import numpy as np
import pytest

from galerkin.model import solve_static
from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import load_scenario
from validation import exact

L, S, MU, G = 100.0, 196200.0, 6.4, 9.81


def point_tail_bound(forces, modes):
    """Bound on the truncated tail of point-force series: sum|F| 2 L / (pi^2 S N), m.

    The modal amplitude of a point force F is 2 F sin sin / (S L k_n^2), so the
    tail beyond N is at most sum|F| 2 L / (S pi^2) sum_{n>N} 1/n^2 < ... / N.
    """
    return float(np.sum(np.abs(forces))) * 2 * L / (math.pi**2 * S * modes)


def test_self_weight_sag():
    # No support, no cabin, EI = 0: the exact sag is the parabola mu g x (x - L) / (2 S).
    # The self-weight coefficients fall like 1/n^3 (odd n only): the tail is below
    # 4 mu g L^2 / (pi^3 S) * sum_{odd n > N} n^-3 < mu g L^2 / (pi^3 S N^2).
    modes = 64
    sc = load_scenario("bare-string", ["cabin.load=none", "rope.bending_stiffness=0", f"galerkin.modes={modes}"])
    st = solve_static(sc)
    ref = exact.self_weight(st.x, L, S, MU, G)
    bound = MU * G * L**2 / (math.pi**3 * S * modes**2)
    assert np.max(np.abs(st.w - ref)) < bound
    assert st.max_sag == pytest.approx(MU * G * L**2 / (8 * S), abs=bound)


def self_weight_bound(modes):
    """Bound on the truncated self-weight series, mu g L^2 / (pi^3 S N^2), m (test_self_weight_sag).

    With the residual flexibility (the default) the point forces' tails are
    restored exactly, so this smooth load's tail is all that is left.
    """
    return MU * G * L**2 / (math.pi**3 * S * modes**2)


@pytest.mark.parametrize("residual", [True, False])
def test_point_load_between_fixed_sheaves_and_reactions(residual):
    # Seed level 1 (two sheaves on penalty springs 1e6 N/m, cabin weight at 25 m)
    # against string_static with the same springs: equal up to the series tail,
    # the point-force tail for the plain series (256 modes), only the self-weight's
    # with the residual flexibility (64 modes: a bound 130 times tighter).
    modes = 64 if residual else 256
    sc = load_scenario(
        "level1",
        [
            "rope.bending_stiffness=0",
            f"galerkin.modes={modes}",
            f"galerkin.residual_flexibility={str(residual).lower()}",
        ],
    )
    st = solve_static(sc)
    springs = [(50.0, 0.0, 1e6), (60.0, 0.0, 1e6)]
    w_ref, f_ref = exact.string_static(st.x, L, S, MU, G, springs=springs, loads=[(25.0, 400 * G)])
    bound = self_weight_bound(modes) if residual else point_tail_bound([400 * G, *f_ref], modes)
    assert np.max(np.abs(st.w - w_ref)) < bound
    # A reaction error dF moves the rope by dF / k_c at the sheave; the rope error
    # there is below the bound, so dF < k_c-weighted bound (k_c >> string stiffness
    # S (1/50 + 1/10) ~ 2.4e4 N/m, hence dF ~ 2.4e4 * bound).
    assert np.max(np.abs(st.sheave_forces - f_ref)) < 2.4e4 * bound + 1e-6 * f_ref.max()


def test_seed_level1_static_deflection():
    # The seed reports about -0.35 m at 25 m for 400 kg and -0.6 m for 800 kg, read
    # off plots to two digits: accept +-0.01 m (+-0.02 m for the 0.6 value).
    for mass, expected, tol in ((400.0, -0.35, 0.01), (800.0, -0.6, 0.02)):
        st = solve_static(load_scenario("level1", [f"cabin.mass={mass}"]))
        assert np.interp(25.0, st.x, st.w) == pytest.approx(expected, abs=tol)


def test_sprung_sheaves_sink_by_force_over_stiffness():
    # Level 2: contact and sheave springs in series, k = k_c k_s / (k_c + k_s);
    # each sheave top sinks by F / k_s (the preload carries its own weight).
    # With the residual flexibility only the self-weight's series tail is left (64 modes).
    modes = 64
    sc = load_scenario("level2", ["rope.bending_stiffness=0", f"galerkin.modes={modes}"])
    st = solve_static(sc)
    k = 1e6 * 2e5 / (1e6 + 2e5)
    w_ref, f_ref = exact.string_static(
        st.x, L, S, MU, G, springs=[(50.0, 0.0, k), (60.0, 0.0, k)], loads=[(25.0, 400 * G)]
    )
    bound = self_weight_bound(modes)
    assert np.max(np.abs(st.w - w_ref)) < bound
    sink = np.array([st.extra["sheave1_displacement_m"], st.extra["sheave2_displacement_m"]])
    assert np.allclose(sink, -st.sheave_forces / 2e5, rtol=1e-12)
    assert np.allclose(st.sheave_points[:, 1], sink, rtol=1e-12)


def test_lifted_off_sheave_carries_nothing():
    # A sheave 1 m below the rope line is clear of the rope: zero force, and the
    # rope is the single-support exact solution (up to the self-weight's series tail).
    sc = load_scenario("level1", ["support.sheave_top=[0.0, -1.0]", "rope.bending_stiffness=0", "galerkin.modes=64"])
    st = solve_static(sc)
    assert st.sheave_forces[1] == 0.0
    w_ref, f_ref = exact.string_static(st.x, L, S, MU, G, springs=[(50.0, 0.0, 1e6)], loads=[(25.0, 400 * G)])
    assert np.max(np.abs(st.w - w_ref)) < self_weight_bound(64)
    assert np.interp(60.0, st.x, st.w) > -1.0


@pytest.mark.parametrize("name, overrides", [("level3", []), ("reference", []), ("reference", ["cabin.position=30"])])
def test_rocker_moment_balance(name, overrides):
    # The pivot moment of the static solution (exact.rocker_moment, an independent
    # evaluation) vanishes to the root finder's precision: relative to the moment
    # scale a * sum F it must be below 1e-9 (brentq stops at 1e-15 rad). The angle
    # itself against the exact string's root: tests/validation/test_reference_statics.py.
    sc = load_scenario(name, overrides)
    st = solve_static(sc)
    s = sc.support
    total = s.body_mass + 2 * s.sheave_mass
    moment = exact.rocker_moment(st.sheave_forces, st.sheave_points, s.pivot, st.rocker_angle, s.axle_height, total, G)
    assert abs(moment) < 1e-9 * s.half_spacing * st.sheave_forces.sum()
    assert np.all(st.sheave_forces > 0)


def test_heavier_left_side_tilts_rocker_positive():
    # Level 3 (sheave tops on the anchor line): the cabin at 25 m loads the left
    # field, the rocker turns counter-clockwise (phi > 0); at 75 m it turns back.
    left = solve_static(load_scenario("level3", ["cabin.position=25"]))
    right = solve_static(load_scenario("level3", ["cabin.position=75"]))
    assert left.rocker_angle > 0 > right.rocker_angle


@pytest.mark.parametrize(
    "overrides, words",
    [
        (["support.pivot=[55.0, -5.0]"], "off both rocker sheaves"),
        (["support.body_mass=1e6", "support.axle_height=2.0"], "support."),
    ],
)
def test_rocker_without_stable_equilibrium_is_a_scenario_error(overrides, words):
    with pytest.raises(ScenarioError, match=words) as info:
        solve_static(load_scenario("reference", overrides))
    assert "\n" not in str(info.value)


def test_static_grid_holds_supports_and_cabin():
    st = solve_static(load_scenario("level1"))
    for x in (25.0, 50.0, 60.0):
        assert np.any(st.x == x)
    assert st.cabin_x == 25.0 and st.cabin_force == pytest.approx(400 * G)


def test_sprung_sheaves_against_the_exact_string_on_series_springs():
    # Level 1 with the sheaves on springs of 2e5 N/m (five times softer than the contact): the sheave
    # tops are at support.sheave_top with no rope load, so each support is the contact spring in series
    # with the sheave's, k = 1 / (1/k_c + 1/k_s), at the unloaded top (exact.string_static). EI = 0 and
    # the residual flexibility: the self-weight series tail is the only error (bound of 64 modes).
    k_s = 2e5
    sc = load_scenario(
        "level1",
        ["support.type=sprung", f"support.spring_stiffness={k_s}", "rope.bending_stiffness=0", "galerkin.modes=64"],
    )
    st = solve_static(sc)
    k = 1.0 / (1.0 / sc.support.contact_stiffness + 1.0 / k_s)
    springs = [(x, y, k) for x, y in zip(sc.support.sheave_x, sc.support.sheave_top)]
    w_ref, f_ref = exact.string_static(st.x, L, S, MU, G, springs=springs, loads=[(25.0, 400 * G)])
    assert np.all(f_ref > 0)
    assert np.max(np.abs(st.w - w_ref)) < self_weight_bound(64)
    np.testing.assert_allclose(st.sheave_forces, f_ref, rtol=1e-4)
    # the springs carry the load: they are compressed by F / k_s, 9 mm and 18 mm here
    assert np.min(f_ref) / k_s > 5e-3
