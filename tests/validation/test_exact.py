"""The exact references themselves, held against independent closed forms."""

import math

import numpy as np

from validation import exact

L, S, MU, G = 100.0, 196200.0, 6.4, 9.81


def test_midspan_point_load_plus_self_weight():
    # Closed form: w(L/2) = -P L / (4 S) - mu g L^2 / (8 S); exact to rounding.
    w, _ = exact.string_static([50.0], L, S, MU, G, loads=[(50.0, 3924.0)])
    expected = -3924.0 * L / (4 * S) - MU * G * L**2 / (8 * S)
    assert abs(w[0] - expected) < 1e-12


def test_rigid_supports_carry_the_load_and_hold_the_rope():
    # Rigid supports at 50 and 60 m: w there is the support height, and the
    # reactions plus the anchors' reactions carry the whole load (vertical balance).
    x = np.linspace(0, L, 2001)
    w, forces = exact.string_static(x, L, S, MU, G, springs=[(50.0, 0.0, math.inf), (60.0, 0.0, math.inf)],
                                    loads=[(25.0, 3924.0)])
    assert np.allclose(np.interp([50.0, 60.0], x, w), 0.0, atol=1e-12)
    slope_left, slope_right = (w[1] - w[0]) / (x[1] - x[0]), (w[-1] - w[-2]) / (x[1] - x[0])
    anchors = -S * slope_left + S * slope_right  # upward anchor forces on the rope
    # One-sided differences carry O(mu g dx) error: 6.4 * 9.81 * 0.05 ~ 3 N.
    assert abs(anchors + forces.sum() - (MU * G * L + 3924.0)) < 5.0
    # The seed's level-1 number: about 0.35 m at 25 m for 400 kg.
    assert abs(np.interp(25.0, x, w) + 0.35) < 0.01


def test_moving_force_series_matches_the_early_time_solution():
    # Before the first reflection the modal series must reproduce
    # -P v t / (S (1 + v/c)) under the load. With the closed-form quasi-static
    # tail the series error is O(1/N^2); 2000 modes leave < 1e-5 relative.
    v, force = 20.0, 3924.0
    t = np.linspace(0.05, 0.95 * exact.first_reflection_time(L, S, MU, v), 12)
    series = np.array([exact.moving_force_modal([v * ti], [ti], L, S, MU, force, v)[0, 0] for ti in t])
    closed = exact.moving_force_under_load(t, S, MU, force, v)
    assert np.max(np.abs(series - closed) / np.abs(closed)) < 1e-5


def test_frequencies_are_n_c_over_2L():
    f = exact.string_frequencies(np.arange(1, 5), L, S, MU)
    assert np.allclose(f, np.arange(1, 5) * math.sqrt(S / MU) / (2 * L), rtol=1e-14)


def test_rocker_moment_balances_symmetric_forces():
    points = np.array([[50.0, 0.55], [60.0, 0.55]])
    assert exact.rocker_moment([1000.0, 1000.0], points, (55.0, 0.0), 0.0, 0.3, 230.0, G) == 0.0
    # A heavier left side turns the rocker counter-clockwise (positive).
    assert exact.rocker_moment([2000.0, 1000.0], points, (55.0, 0.0), 0.0, 0.3, 230.0, G) > 0
