"""The exact string with a stepped horizontal tension (validation.exact.stepped_string_static and the
towers on it), held against its own equations and the constant-tension string."""

import math

import numpy as np
import pytest

from validation import exact

L, H_RIGHT, S, MU, G = 100.0, 8.0, 196200.0, 6.4, 9.81
Q = MU * G * math.hypot(1.0, H_RIGHT / L)  # weight per horizontal metre, N/m
#: Two steps of H, one at a spring (50 m) and one at a free point (75 m); a load at 20 m.
STEPS = exact.SteppedTension(np.array([50.0, 75.0]), np.array([190000.0, 196200.0, 203000.0]))
SPRINGS = [(50.0, 5.5, 1.0e6), (62.0, 6.3, 2.0e5)]
LOADS = [(20.0, 3924.0)]


def test_without_steps_it_is_the_inclined_constant_tension_string():
    x = np.linspace(0.0, L, 401)
    w, forces, _ = exact.stepped_string_static(x, L, H_RIGHT, exact.constant_tension(S), MU, G, SPRINGS, LOADS)
    w_ref, f_ref = exact.inclined_string_static(x, L, H_RIGHT, S, MU, G, SPRINGS, LOADS)
    np.testing.assert_allclose(w, w_ref, rtol=0, atol=1e-12 * H_RIGHT)
    np.testing.assert_allclose(forces, f_ref, rtol=1e-11)


def test_the_stepped_string_holds_its_ends_springs_and_piecewise_equation():
    # (H y')' = q between the point forces with H constant on each piece: the second difference of y is q / H
    # there; y(0) = 0, y(L) = h; each spring pushes k (y_i - y(x_i))
    x = np.linspace(0.0, L, 10001)  # the pieces are parabolas: the second difference is exact but for rounding
    w, forces, _ = exact.stepped_string_static(x, L, H_RIGHT, STEPS, MU, G, SPRINGS, LOADS)
    assert abs(w[0]) < 1e-12 and abs(w[-1] - H_RIGHT) < 1e-12
    at = np.array([s[0] for s in SPRINGS])
    w_at = exact.stepped_string_static(at, L, H_RIGHT, STEPS, MU, G, SPRINGS, LOADS)[0]
    np.testing.assert_allclose(forces, [k * (y - wi) for (_, y, k), wi in zip(SPRINGS, w_at)], rtol=1e-12)
    dx = x[1] - x[0]
    curvature = (w[2:] - 2 * w[1:-1] + w[:-2]) / dx**2
    inner = x[1:-1]
    points = [20.0, 50.0, 62.0, 75.0]
    away = np.min(np.abs(inner[:, None] - np.array(points)[None, :]), axis=1) > 2 * dx
    expected = Q / STEPS.at(inner, right=True)
    np.testing.assert_allclose(curvature[away], expected[away], rtol=1e-6)


def test_the_flux_jumps_by_each_point_force_and_is_continuous_across_a_bare_step():
    # H y' from both sides: -F at a spring (up on the rope), +P at the load, continuous at 75 m (a step of H
    # alone); the slopes the closure gives are those of the deflection line (one-sided differences)
    def w_fun(at: np.ndarray) -> np.ndarray:
        return exact.stepped_string_static(at, L, H_RIGHT, STEPS, MU, G, SPRINGS, LOADS)[0]

    _, forces, slope = exact.stepped_string_static(np.zeros(1), L, H_RIGHT, STEPS, MU, G, SPRINGS, LOADS)
    at = np.array([20.0, 50.0, 62.0, 75.0])
    left, right = slope(at, False), slope(at, True)
    step = 1e-6
    np.testing.assert_allclose(left, (w_fun(at) - w_fun(at - step)) / step, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(right, (w_fun(at + step) - w_fun(at)) / step, rtol=1e-6, atol=1e-8)
    jump = STEPS.at(at, True) * right - STEPS.at(at, False) * left
    np.testing.assert_allclose(jump, [3924.0, -forces[0], -forces[1], 0.0], rtol=1e-9, atol=1e-6)


def test_roller_steps_add_each_horizontal_push_and_hold_s_at_the_anchor():
    points, forces, slopes = np.array([60.0, 40.0, 45.0]), np.array([2000.0, 1000.0, -500.0]), np.array([0.1, 0.2, 0.3])
    steps = exact.roller_steps(points, forces, slopes, S)
    np.testing.assert_array_equal(steps.knots, [40.0, 45.0, 60.0])
    np.testing.assert_allclose(np.diff(steps.values), [200.0, -150.0, 200.0], rtol=1e-12)
    assert steps.values[-1] == S
    fixed = exact.roller_steps(points, forces, slopes, S, "fixed")
    assert fixed.values[0] + fixed.values[-1] == pytest.approx(2 * S, rel=1e-15)
    np.testing.assert_allclose(np.diff(fixed.values), np.diff(steps.values), rtol=1e-12)


def test_stepped_towers_keep_the_tension_magnitude_through_each_sheave():
    # Three stiff sheaves on a kink of a climbing span: the tension's magnitude H sqrt(1 + y'^2) is the same on
    # both sides of each sheave (a frictionless sheave) but for the mean slope in place of the bisector's,
    # (kink / 2)^2 t (1 + t^2) smaller: measured 1.0e-5 of S at kinks of 0.06 rad; H = S beyond the last one
    # (the counterweight), and each step is its sheave's F t. Constant H would break it by F t, 0.2-1 % of S here.
    tower = exact.FixedTower(((39.0, 7.0, 1.0e9), (40.0, 7.12, 1.0e9), (41.0, 7.18, 1.0e9)))
    loads = [(70.0, 3924.0)]
    r = exact.tower_contacts(L, S, MU, G, [tower], loads, H_RIGHT, stepped=exact.Stepping())
    forces, points, steps = r.forces, r.points, r.tension
    springs = list(tower.springs)
    _, _, slope = exact.stepped_string_static(points[:, 0], L, H_RIGHT, steps, MU, G, springs, loads)
    left, right = slope(points[:, 0], False), slope(points[:, 0], True)
    magnitude_left = steps.at(points[:, 0], False) * np.hypot(1.0, left)
    magnitude_right = steps.at(points[:, 0], True) * np.hypot(1.0, right)
    np.testing.assert_allclose(magnitude_right, magnitude_left, rtol=2e-5)
    np.testing.assert_allclose(np.diff(steps.values), forces * 0.5 * (left + right), rtol=1e-9)
    assert steps.values[-1] == S and np.all(forces * 0.5 * (left + right) > 1e-3 * S)


def test_stepped_towers_with_loads_pushing_normal_step_at_the_loads_too():
    tower = exact.FixedTower(((40.0, 6.8, 1.0e9),))
    loads = [(70.0, 3924.0)]
    plain = exact.tower_contacts(L, S, MU, G, [tower], loads, H_RIGHT, stepped=exact.Stepping()).tension
    pushed = exact.tower_contacts(L, S, MU, G, [tower], loads, H_RIGHT, stepped=exact.Stepping(loads=True)).tension
    np.testing.assert_array_equal(plain.knots, [40.0])
    np.testing.assert_array_equal(pushed.knots, [40.0, 70.0])
    # the load pushes the rope down and uphill along its normal: H falls by P t across it, going right
    assert 0 < pushed.values[1] - pushed.values[2] < 3924.0 * 0.2


def test_towers_statics_without_steps_is_unchanged_by_the_stepped_option():
    tower = exact.BatteryTower((50.0, 6.0), ((1.0, 0.3, 60.0),), 0.25, 40.0, 1.0e6)
    args = (L, S, MU, G, [tower], [(20.0, 3924.0)], H_RIGHT, True)
    plain = exact.tower_contacts(*args)
    angles, forces = plain.angles, plain.forces
    stepped = exact.tower_contacts(*args, stepped=exact.Stepping())
    stepped_angles, stepped_forces = stepped.angles, stepped.forces
    # the two rollers' horizontal pushes lower H on the left by 2 F t, 1.7 % of S: the forces move by 1.1 %
    assert 3e-3 < np.max(np.abs(stepped_forces / forces - 1)) < 3e-2
    # without steps the one function's tension is S throughout (it was a second function's equal output)
    assert len(plain.tension.knots) == 0 and plain.tension.values[0] == S
    assert not np.allclose(stepped_angles, angles, rtol=0, atol=1e-9)
