"""The built-in ``line``: three towers with batteries on a climbing rope, three cabins (issue: real lines)."""

import numpy as np

from galerkin.model import solve_static as galerkin_static
from ropeway_spec.scenario import load_scenario
from validation import metrics

LINE = load_scenario("line")


def test_the_line_is_three_battery_towers_four_climbing_spans_and_a_train_of_three_cabins():
    s = LINE
    pivots = [t.pivot[0] for t in s.towers]
    spans = np.diff([0.0, *pivots, s.rope.span])
    assert [t.type for t in s.towers] == ["battery"] * 3 and [t.sheave_count for t in s.towers] == [4, 8, 4]
    assert spans.tolist() == [100.0, 140.0, 120.0, 80.0] and s.rope.right_height == 60.0
    assert (s.sheave_count, s.beam_count) == (16, 13)
    assert [c.position for c in s.cabins] == [250.0, 130.0, 10.0]
    assert {c.speed for c in s.cabins} == {6.0} and s.simulation.duration == 20.0
    assert s.galerkin.roller_push == "normal"


def test_galerkin_line_statics_are_the_exact_string_polygon_with_every_beam_balanced():
    # the exact statics of every battery on the string (validation.exact.towers_statics, the normal push as the
    # scenario's): measured 2.9e-6 of each roller's force and 9e-6 of the largest beam angle
    angles, forces, _ = metrics.exact_towers(LINE)
    result = galerkin_static(LINE)
    np.testing.assert_allclose(result.sheave_forces, forces, rtol=2e-5)
    np.testing.assert_allclose(result.beam_angles, angles, rtol=0, atol=1e-4 * np.max(np.abs(angles)))


def test_multibody_line_statics_are_near_the_string_by_the_rollers_horizontal_pushes():
    # The multibody cable over frictionless rollers keeps its tension's magnitude through each roller, so the
    # horizontal tension steps by F t at every roller (t the rope's slope, 0.08-0.19 here) where the string keeps
    # it at S: measured 0.2-3.8 % of each roller's force (largest on each battery's last roller), 0.78 % of the
    # largest beam angle; on the level battery4 0.63 % (README, "The line").
    from mbs_ropeway.model import solve_static as mbs_static

    angles, forces, _ = metrics.exact_towers(LINE)
    result = mbs_static(LINE)
    np.testing.assert_allclose(result.sheave_forces, forces, rtol=0.045)
    np.testing.assert_allclose(result.beam_angles, angles, rtol=0, atol=0.01 * np.max(np.abs(angles)))


def test_multibody_line_statics_against_the_stepped_tension_polygon():
    # The polygon with H stepped by F t at every roller (t the rope's mean slope, the push normal to the rope;
    # H = S in the counterweight's span; validation.exact.stepped_towers_statics) is the frictionless cable's
    # statics. The multibody's rope does step (its left anchor's H is 189819 N, the polygon's 189275 N: 0.28 %
    # of S), but its roller forces lie 0.04-3.0 % from the polygon's (the constant-H polygon's: 0.24-3.8 %) and
    # its beam angles within 0.36 % of the largest: its pushes on the batteries are 12-20 % more horizontal than
    # F t, i.e. not normal to its rope (README, "The line"), so the stepped string alone does not bring the
    # two within the 1 % static gate.
    from mbs_ropeway.model import solve_static as mbs_static
    from validation import exact

    angles, forces, _, tension = metrics.exact_towers_tension(LINE, exact.Stepping())
    result = mbs_static(LINE)
    assert tension.values[-1] == LINE.rope.tension and len(tension.knots) == LINE.sheave_count
    left = result.extra["horizontal_tension_left_N"]
    assert abs(left - tension.values[0]) < 0.004 * LINE.rope.tension
    np.testing.assert_allclose(result.sheave_forces, forces, rtol=0.032)
    np.testing.assert_allclose(result.beam_angles, angles, rtol=0, atol=0.004 * np.max(np.abs(angles)))
