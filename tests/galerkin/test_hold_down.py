"""Hold-down rollers (support.side = "below") in the Galerkin model against the exact string polygon.

A hold-down roller is a contact from below: the rope runs under its bottom,
which pushes it down while the rope presses up into it. The exact string
takes it as a spring at that bottom whose force comes out downward
(validation.exact.string_static); the models report its magnitude.
"""

import math

import numpy as np
import pytest

from galerkin.model import simulate, solve_static
from ropeway_spec.scenario import load_scenario
from ropeway_xcheck.cli import main
from validation import exact
from validation.metrics import exact_towers

L, S, MU, G = 100.0, 196200.0, 6.4, 9.81
#: Level 1 with two hold-down rollers whose bottoms are 1 m below the anchors' line: the rope,
#: sagging 0.4 m there, is pulled down onto both (EI = 0, 64 modes).
HOLD_DOWN = ["support.side=below", "support.sheave_top=[-1.0, -1.0]", "rope.bending_stiffness=0", "galerkin.modes=64"]


def self_weight_bound(modes: int) -> float:
    """The self-weight series' tail, mu g L^2 / (pi^3 S N^2), m (tests/galerkin/test_static.py)."""
    return MU * G * L**2 / (math.pi**3 * S * modes**2)


def test_fixed_hold_down_rollers_are_the_string_polygon_pushed_down():
    # The exact string on springs at the rollers' bottoms: both forces downward (in contact);
    # the model within the self-weight tail (measured: w 1.9e-5 m, forces 1.3e-2 N of 3258 N).
    st = solve_static(load_scenario("level1", HOLD_DOWN))
    w_ref, f_ref = exact.string_static(st.x, L, S, MU, G, [(50.0, -1.0, 1e6), (60.0, -1.0, 1e6)], [(25.0, 400 * G)])
    assert np.all(f_ref < 0)
    bound = self_weight_bound(64)
    assert np.max(np.abs(st.w - w_ref)) < bound
    assert np.max(np.abs(st.sheave_forces + f_ref)) < 2.4e4 * bound + 1e-6 * np.abs(f_ref).max()
    assert np.array_equal(st.sheave_points, [[50.0, -1.0], [60.0, -1.0]])


def test_sprung_hold_down_rollers_rise_by_force_over_stiffness():
    # Contact and roller spring in series; the rope pushes each roller up by F / k_s.
    sc = load_scenario("level2", HOLD_DOWN)
    st = solve_static(sc)
    k = 1e6 * 2e5 / (1e6 + 2e5)
    w_ref, f_ref = exact.string_static(st.x, L, S, MU, G, [(50.0, -1.0, k), (60.0, -1.0, k)], [(25.0, 400 * G)])
    assert np.max(np.abs(st.w - w_ref)) < self_weight_bound(64)
    assert np.allclose(st.sheave_points[:, 1], -1.0 + st.sheave_forces / 2e5, rtol=0, atol=1e-12)


def test_a_roller_the_rope_drops_away_from_carries_nothing():
    # The second roller's bottom 1 m above the anchors' line: the rope hangs clear below it.
    st = solve_static(load_scenario("level1", ["support.side=below", "support.sheave_top=[-1.0, 1.0]"]))
    assert st.sheave_forces[0] > 0 and st.sheave_forces[1] == 0.0
    assert np.interp(60.0, st.x, st.w) < 1.0


def hold_down_rocker(extra=()):
    """The reference rocker hanging below its pivot (axle 0.3 m under it) with hold-down rollers."""
    return ["support.side=below", "support.pivot=[55.0, -0.5]", "support.axle_height=-0.3", *extra]


def test_hold_down_rocker_balances_on_the_exact_string():
    # The rollers' bottoms at (+-a, d - R) in the rocker frame; the rope pushes them up, so the
    # pivot moment of the downward forces on the rope and the weight vanishes, and the exact string
    # on springs at the model's contact points carries the model's forces (pushing down).
    sc = load_scenario("reference", hold_down_rocker(["rope.bending_stiffness=0", "galerkin.modes=64"]))
    st = solve_static(sc)
    s = sc.support
    frame_y = np.cos(st.rocker_angle) * (s.axle_height - s.sheave_radius)
    assert st.sheave_points[:, 1].mean() == pytest.approx(s.pivot[1] + frame_y, abs=1e-12)
    springs = [(x, y, 1e6) for x, y in st.sheave_points]
    _, f_ref = exact.string_static(st.sheave_points[:, 0], L, S, MU, G, springs)
    assert np.all(f_ref < 0)
    assert np.max(np.abs(st.sheave_forces + f_ref)) < 2.4e4 * self_weight_bound(64) + 1e-6 * np.abs(f_ref).max()
    total = s.body_mass + 2 * s.sheave_mass
    moment = exact.rocker_moment(-st.sheave_forces, st.sheave_points, s.pivot, st.rocker_angle, s.axle_height, total, G)
    assert abs(moment) < 1e-9 * s.half_spacing * st.sheave_forces.sum()


@pytest.mark.parametrize("position", [20.0, 55.0, 80.0])
def test_eight_roller_hold_down_battery_against_the_exact_string(position):
    # battery8-hold-down (three levels hanging below the pivot, every roller pushing the rope down) with
    # the cabin's weight left of, on and right of the battery: the exact string polygon with every beam in
    # moment balance (validation.exact.tower_contacts, side -1). Measured (64 modes, EI = 0): forces
    # within 8.0e-7 of each roller's own, beam angles within 5.1e-5 of the largest, contact points
    # within 6.9e-7 m. The level start leaves the inner rollers without contact, so this also holds
    # the static solve's start from the bilateral root (galerkin.static). Tolerances: 1e-5, 4e-4, 1e-5 m.
    s = load_scenario("battery8-hold-down", [f"cabin.position={position}", "cabin.load=force", *HOLD_DOWN[2:]])
    angles, forces, points = exact_towers(s)
    st = solve_static(s)
    assert st.sheave_forces.shape == (8,) and st.beam_angles.shape == (7,) and np.all(forces > 0)
    scale = np.abs(angles).max()
    assert scale > 1e-2  # the beams turn by tens of mrad
    np.testing.assert_allclose(st.sheave_forces, forces, rtol=1e-5)
    np.testing.assert_allclose(st.beam_angles, angles, atol=4e-4 * scale, rtol=0)
    np.testing.assert_allclose(st.sheave_points, points, atol=1e-5)
    assert st.solver["static_residual"] < 1e-9


def test_a_standing_cabin_stays_at_the_hold_down_equilibrium():
    # Radau from the static state with the cabin standing at 30 m: nothing moves.
    sc = load_scenario(
        "reference",
        hold_down_rocker(["cabin.speed=0", "cabin.position=30", "galerkin.modes=32", "galerkin.solver=Radau"])
        + ["simulation.duration=0.2"],
    )
    run = simulate(sc)
    st = run.static
    assert np.all(st.sheave_forces > 0)
    assert np.max(np.abs(run.sheave_forces - st.sheave_forces)) < 1e-6 * st.sheave_forces.max()
    assert np.max(np.abs(run.rocker_angle - st.rocker_angle)) < 1e-9


@pytest.mark.parametrize(
    "argv, words",
    [
        (["level1", "--set", "support.side=under"], "support.side: must be one of"),
        (["level1", "--set", "support.side=below", "--set", "support.sheave_top=[-30.0, -30.0]"], "support.side"),
        (["reference", *sum((["--set", o] for o in hold_down_rocker()), [])], "galerkin.solver"),
    ],
)
def test_bad_input_exits_2_with_one_line_naming_the_key(tmp_path, capsys, argv, words):
    # The second: rollers 30 m down would hold the rope through themselves (it rests above them);
    # the third: the modal integrator carries only sheaves under the rope (a run, not --static).
    out = tmp_path / "out"
    static = [] if words == "galerkin.solver" else ["--static"]
    assert main(["galerkin", *argv, *static, "--no-figures", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err
    assert not out.exists()
