"""Hold-down rollers (support.side = "below") in the multibody model against the exact string polygon.

The rope runs under the rollers' circles, which push it down through the same
frictionless circle contact (it acts on whichever side of the circle the rope
lies); the contact points are the rollers' bottoms. The exact string takes
each roller as a spring at its bottom whose force comes out downward
(validation.exact.string_static); the model reports its magnitude.
"""

from __future__ import annotations

import numpy as np
import pytest

from mbs_ropeway.model import simulate, solve_static
from ropeway_spec.scenario import from_dict, load_scenario
from ropeway_xcheck.cli import main
from validation import exact
from validation.metrics import exact_towers

L, S, MU, G = 100.0, 196200.0, 6.4, 9.81


def _on_exact_string(st, loads=()):
    """The exact string's forces (up on the rope) on springs of 1e6 N/m at the model's contact points, N."""
    springs = [(x, y, 1e6) for x, y in st.sheave_points]
    return exact.string_static(st.sheave_points[:, 0], L, S, MU, G, springs, loads)[1]


def test_fixed_hold_down_rollers_are_the_string_polygon_pushed_down():
    # Level 1 with the rollers' bottoms 1 m below the anchors' line, the cabin's weight at 25 m.
    # Measured: forces 0.17 % and 0.05 % off, w 5.5e-4 m (level 1's sheaves from above: 0.023 %,
    # 0.016 %, 6.3e-4 m, the element length's first-order error under the cabin).
    sc = load_scenario("level1", ["support.side=below", "support.sheave_top=[-1.0, -1.0]", "cabin.load=force"])
    st = solve_static(sc)
    w_ref, f_ref = exact.string_static(st.x, L, S, MU, G, [(50.0, -1.0, 1e6), (60.0, -1.0, 1e6)], [(25.0, 400 * G)])
    assert np.all(f_ref < 0)
    assert np.allclose(st.sheave_forces, -f_ref, rtol=3e-3)
    assert np.max(np.abs(st.w - w_ref)) < 1e-3
    assert np.allclose(st.sheave_points, [[50.0, -1.0], [60.0, -1.0]], atol=1e-12)


def hold_down_rocker(extra=()):
    """The reference rocker hanging below its pivot (axle 0.3 m under it) with hold-down rollers."""
    return ["support.side=below", "support.pivot=[55.0, -0.5]", "support.axle_height=-0.3", *extra]


def test_hold_down_rocker_balances_on_the_exact_string():
    # The exact string on the model's contact points carries its forces (measured 0.01 % and
    # 0.17 %), and their vertical parts balance the pivot moment within 2e-3 of F a (the contacts
    # push along the rope's normal; measured 1.8e-3). Allowed: 0.5 % and 4e-3.
    sc = load_scenario("reference", hold_down_rocker())
    st = solve_static(sc)
    f_ref = _on_exact_string(st)
    assert np.all(f_ref < 0)
    assert np.allclose(st.sheave_forces, -f_ref, rtol=5e-3)
    s = sc.support
    total = s.body_mass + 2 * s.sheave_mass
    moment = exact.rocker_moment(-st.sheave_forces, st.sheave_points, s.pivot, st.rocker_angle, s.axle_height, total, G)
    assert abs(moment) < 4e-3 * s.half_spacing * st.sheave_forces.max()


def test_hold_down_battery_rests_the_rope_under_every_roller():
    # battery4 hanging below its pivot (axles 0.3 m and 0.2 m under each beam's pivot): all four
    # rollers push the rope down, the forces those of the exact string on their contact points
    # (measured 0.06-0.6 %, the largest at roller 2: 0.5 m elements against rollers 2 m apart, and
    # the counterweight end 29 mm short of L; the Galerkin model's beam angles within 0.4 %).
    # Allowed: 1 %.
    data = load_scenario("battery4", ["cabin.position=30"]).to_dict()
    data["support"] |= {"side": "below", "pivot": [55.0, -0.3]}
    for level, height in zip(data["support"]["level"], (-0.3, -0.2)):
        level["axle_height"] = height
    st = solve_static(from_dict(data))
    f_ref = _on_exact_string(st, [(30.0, 400 * G)])
    assert np.all(f_ref < 0) and np.all(st.sheave_forces > 0)
    assert np.allclose(st.sheave_forces, -f_ref, rtol=1e-2)
    assert np.all(st.sheave_points[:, 1] < -1.0)


@pytest.mark.parametrize("position", [20.0, 55.0, 80.0])
def test_eight_roller_hold_down_battery_against_the_exact_string(position):
    # battery8-hold-down with the cabin's weight left of, on and right of the battery against the exact
    # string polygon with every beam in moment balance (side -1; the rope's push normal to it, as the
    # scenario's galerkin.roller_push). Measured (the scenario's 400 elements, circle contact, EI = 100 N m^2,
    # the material mesh, the settled hinges): contact points within 0.25 mm, beam angles within 0.35 % of the
    # largest, roller forces within 0.30 % of each roller's own (hinges unsettled, mbs.settle_hinges = false:
    # 0.27 mm, 0.46 %, 1.05 %; the vertical push: 0.37 mm, 0.82 %, 2.4 %). The rollers are 1.2 m apart, so a
    # roller's force moves by about S (1/1.2 + 1/1.2) = 3.3e5 N/m times a height difference: 0.1 mm is 33 N,
    # 3 % of a 1000 N roller. Tolerances: 0.6 %, 0.7 %, 1 mm.
    s = load_scenario("battery8-hold-down", [f"cabin.position={position}", "cabin.load=force"])
    angles, forces, points = exact_towers(s)
    st = solve_static(s)
    assert st.sheave_forces.shape == (8,) and st.beam_angles.shape == (7,) and np.all(forces > 0)
    scale = np.abs(angles).max()
    np.testing.assert_allclose(st.beam_angles, angles, atol=0.007 * scale, rtol=0)
    np.testing.assert_allclose(st.sheave_forces, forces, rtol=0.006)
    np.testing.assert_allclose(st.sheave_points, points, atol=1e-3)


def test_a_standing_cabin_stays_at_the_hold_down_equilibrium():
    run = simulate(
        load_scenario(
            "reference", hold_down_rocker(["cabin.speed=0", "cabin.position=30"]) + ["simulation.duration=0.05"]
        )
    )
    st = run.static
    assert np.max(np.abs(run.sheave_forces - st.sheave_forces)) < 1e-3 * st.sheave_forces.max()
    assert np.max(np.abs(run.rocker_angle - st.rocker_angle)) < 1e-5


def test_a_rope_resting_above_a_hold_down_roller_exits_2_naming_the_key(tmp_path, capfd):
    # Rollers 30 m down: the static solve finds the rope above them (on top, not held under).
    out = tmp_path / "out"
    args = ["level1", "--set", "support.side=below", "--set", "support.sheave_top=[-30.0, -30.0]"]
    assert main(["mbs", *args, "--static", "--no-figures", "--out", str(out)]) == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "support.side: the rope rests above hold-down roller" in err[0]
    assert not out.exists()


def test_a_roller_the_rope_drops_away_from_carries_nothing():
    # The second roller's bottom 1 m above the anchors' line: the rope hangs clear below it.
    st = solve_static(load_scenario("level1", ["support.side=below", "support.sheave_top=[-1.0, 1.0]"]))
    assert st.sheave_forces[0] > 0 and st.sheave_forces[1] < 1.0
