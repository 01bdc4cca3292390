"""The built-in ``line``: three towers with batteries on a climbing rope, three cabins (issue: real lines)."""

import numpy as np

from galerkin.model import solve_static as galerkin_static
from ropeway_spec.scenario import load_scenario
from validation import metrics

LINE = load_scenario("line")
#: The line with the string of the issue (S throughout): the numbers of the earlier sessions.
CONSTANT = load_scenario("line", ["galerkin.horizontal_tension=constant"])


def test_the_line_is_three_battery_towers_four_climbing_spans_and_a_train_of_three_cabins():
    s = LINE
    pivots = [t.pivot[0] for t in s.towers]
    spans = np.diff([0.0, *pivots, s.rope.span])
    assert [t.type for t in s.towers] == ["battery"] * 3 and [t.sheave_count for t in s.towers] == [4, 8, 4]
    assert spans.tolist() == [100.0, 140.0, 120.0, 80.0] and s.rope.right_height == 60.0
    assert (s.sheave_count, s.beam_count) == (16, 13)
    assert [c.position for c in s.cabins] == [250.0, 130.0, 10.0]
    assert {c.speed for c in s.cabins} == {6.0} and s.simulation.duration == 20.0
    assert s.galerkin.roller_push == "normal" and s.galerkin.horizontal_tension == "stepped"


def test_galerkin_line_statics_are_the_exact_string_polygon_with_every_beam_balanced():
    # the exact statics of every battery on the string (validation.exact.tower_contacts, the normal push as the
    # scenario's), S throughout: measured 2.9e-6 of each roller's force and 9e-6 of the largest beam angle; the
    # line's own, its tension stepped at the rollers: 2.2e-5 and 9.7e-6 (tests/galerkin/test_stepped_tension.py)
    for scenario, rtol in ((CONSTANT, 2e-5), (LINE, 5e-5)):
        angles, forces, _ = metrics.exact_towers(scenario)
        result = galerkin_static(scenario)
        np.testing.assert_allclose(result.sheave_forces, forces, rtol=rtol)
        np.testing.assert_allclose(result.beam_angles, angles, rtol=0, atol=1e-4 * np.max(np.abs(angles)))


def test_multibody_line_statics_are_near_the_string_by_the_rollers_horizontal_pushes():
    # The multibody cable over frictionless rollers keeps its tension's magnitude through each roller, so the
    # horizontal tension steps by F t at every roller (t the rope's slope, 0.08-0.19 here) where the string keeps
    # it at S: measured 0.41-2.28 % of each roller's force (largest on each battery's last roller: 2.28, 1.37,
    # 1.54 %), 0.48 % of the largest beam angle (unsettled hinges, mbs.settle_hinges = false: 0.24-3.8 % and
    # 0.78 %); on the level battery4 0.03 % (README, "The line").
    from mbs_ropeway.model import solve_static as mbs_static

    angles, forces, _ = metrics.exact_towers(CONSTANT)
    result = mbs_static(LINE)
    np.testing.assert_allclose(result.sheave_forces, forces, rtol=0.03)
    np.testing.assert_allclose(result.beam_angles, angles, rtol=0, atol=0.006 * np.max(np.abs(angles)))


def _normal_forces(result, forces: np.ndarray) -> np.ndarray:
    """The polygon's vertical roller forces as the multibody reports them, along the rope's normal: F sqrt(1 +
    t^2), t the multibody rope's mean slope at each roller (over +-0.1 m), N."""
    x = result.sheave_points[:, 0]
    slope = (np.interp(x + 0.1, result.x, result.w) - np.interp(x - 0.1, result.x, result.w)) / 0.2
    return forces * np.hypot(1.0, slope)


def test_multibody_line_statics_against_the_stepped_tension_polygon():
    # The polygon with H stepped by F t at every roller and by P t at every cabin (t the rope's mean slope, the
    # push normal to the rope: the rollers are frictionless, the cabins' carriages slide on frictionless
    # joints; H = S in the counterweight's span; validation.exact.tower_contacts) is the frictionless
    # cable's statics. Measured with the settled hinges (each roller pushes normal to the rope): the left
    # anchor's H 190785 N against the polygon's 190804 N (9e-5 of S; stepped at the rollers alone 189275 N),
    # each roller's normal force within -0.64 .. +0.20 % of the polygon's along its normal (tower 1
    # +0.17..0.20 %, tower 2 +0.02..0.04 %, tower 3 -0.63..-0.64 %, the same without the cabins), the beam
    # angles within 0.20 % of the largest. Unsettled (mbs.settle_hinges = false) the rollers push 12-21 %
    # more horizontally than F t: the left anchor's H 0.50 % of S below the polygon's, the forces -2.0..+1.4 %,
    # the angles 0.29 %. What remains is two differences of the models (README, "The line"): the multibody's
    # counterweight end rests 0.40 m short of L (its rope's reference length is the chord's; the sag and the
    # kinks pull the end in), which the second polygon, its anchor there, takes out (tower 3 -0.13..-0.14 %,
    # the angles 0.05 %); and its weight per arc length where the polygon takes mu g sqrt(1 + (h/L)^2) per
    # horizontal metre on every span (spans sloping 0.07-0.18 against the chord's 0.14: towers 1 and 2 within
    # 0.015 % of the polygon with the polygon's weight, measured by patching it in).
    from mbs_ropeway.model import solve_static as mbs_static
    from validation import exact

    angles, forces, _, tension = metrics.exact_towers_tension(LINE, exact.Stepping(loads=True))
    result = mbs_static(LINE)
    assert tension.values[-1] == LINE.rope.tension and len(tension.knots) == LINE.sheave_count + len(LINE.cabins)
    left = result.extra["horizontal_tension_left_N"]
    assert abs(left - tension.values[0]) < 2e-4 * LINE.rope.tension
    np.testing.assert_allclose(result.sheave_forces, _normal_forces(result, forces), rtol=0.008)
    np.testing.assert_allclose(result.beam_angles, angles, rtol=0, atol=0.0025 * np.max(np.abs(angles)))
    end = result.extra["right_end_shift_m"]
    assert -0.45 < end < -0.35
    short = LINE.with_values(**{"rope.span": LINE.rope.span + end})
    angles, forces, _, _ = metrics.exact_towers_tension(short, exact.Stepping(loads=True))
    np.testing.assert_allclose(result.sheave_forces, _normal_forces(result, forces), rtol=0.0025)
    np.testing.assert_allclose(result.beam_angles, angles, rtol=0, atol=0.001 * np.max(np.abs(angles)))
