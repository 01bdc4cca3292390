"""The exact references themselves, held against independent closed forms."""

import math

import numpy as np
import pytest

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
    w, forces = exact.string_static(
        x, L, S, MU, G, springs=[(50.0, 0.0, math.inf), (60.0, 0.0, math.inf)], loads=[(25.0, 3924.0)]
    )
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


# -- the moving mass (validation.exact.moving_mass_*) --------------------------------------


def _geff(speed):
    return G * (1.0 + speed**2 * MU / S)


def test_a_light_mass_is_the_moving_force_with_effective_gravity():
    # A 1 kg mass relaxes within tau_m = m c / (2 S) = 0.45 ms; from 50 ms on it is
    # the moving force P = m g_eff (the sag's path curvature v^2 mu g / S added to g),
    # whose deflection under the load is the closed form -P v t / (S (1 + v / c)).
    # Both sides are exact: 1e-8 is the ODE tolerance with margin.
    t = np.linspace(0.05, 1.0, 20)
    w, F = exact.moving_mass_under_load(t, L, S, MU, 1.0, 20.0, G)
    assert np.max(np.abs(F / _geff(20.0) - 1.0)) < 1e-8
    expected = exact.self_weight(20.0 * t, L, S, MU, G) + exact.moving_force_under_load(t, S, MU, _geff(20.0), 20.0)
    assert np.max(np.abs(w - expected)) < 1e-8 * np.max(np.abs(expected))


def test_a_nearly_massless_string_gives_the_bessel_closed_form():
    # c -> inf: the pantograph equation tends to the massless string's m v (t F)'' / S + F = m g,
    # with a difference of order v / c (1.4e-3 at mu = 1e-3, 4.5e-4 at 1e-4; measured 1.1e-3,
    # 3.5e-4 of m g): held to v / c, and it must shrink with it.
    t = np.linspace(0.01, 0.5, 30)
    errors = []
    for mu in (1e-3, 1e-4):
        _, F = exact.moving_mass_under_load(t, 1e9, S, mu, 400.0, 20.0, G)  # a far anchor: no reflection
        _, F0 = exact.moving_mass_massless(t, S, 400.0, 20.0, G)
        errors.append(np.max(np.abs(F - F0)) / (400.0 * G))
        assert errors[-1] < 20.0 / math.sqrt(S / mu)
    assert errors[1] < errors[0] / 2


def test_the_bessel_form_solves_the_massless_string_equation():
    # Second differences at h = 1 ms: truncation (h^2/12) d^4(tF)/dt^4, below 1e-5 m g here.
    m, v, h = 400.0, 20.0, 1e-3
    t = np.linspace(0.01, 1.0, 30)
    tF = [s * exact.moving_mass_massless(s, S, m, v, G)[1] for s in (t - h, t, t + h)]
    residual = m * v / S * (tF[2] - 2 * tF[1] + tF[0]) / h**2 + tF[1] / t - m * G
    assert np.max(np.abs(residual)) < 1e-4 * m * G


def test_the_force_is_the_mass_times_its_path_acceleration_plus_weight():
    # F = m (g + d^2/dt^2 w(v t, t)) along the path, w from the integral equation: an independent
    # check of the pantograph solve (the equation the solver integrates has F' only). Second
    # differences at h = 0.25 ms: truncation below 1e-5 m g for tau_m >= 45 ms, so 1e-4 m g.
    h = 2.5e-4
    for m, v in ((400.0, 20.0), (800.0, 40.0), (100.0, 10.0)):
        t = np.linspace(0.01, exact.first_reflection_time(L, S, MU, v) - 0.01, 30)
        w, F = exact.moving_mass_under_load(np.stack([t - h, t, t + h]), L, S, MU, m, v, G)
        assert np.max(np.abs(m * (G + (w[2] - 2 * w[1] + w[0]) / h**2) - F[1])) < 1e-4 * m * G, (m, v)
    _, F = exact.moving_mass_under_load(np.array([0.0, 1e-3, 0.2]), L, S, MU, 400.0, 20.0, G)
    assert F[0] == 0.0 and F[1] < 0.05 * 400.0 * G < 400.0 * G < F[2]  # free fall at entry, then it presses


def test_the_moving_mass_refuses_times_past_the_first_reflection():
    with pytest.raises(ValueError, match="reflection"):  # 2 L / (c + v) = 1.025 s here
        exact.moving_mass_under_load([1.1], L, S, MU, 400.0, 20.0, G)


def test_rocker_swing_roots_in_the_rigid_limits():
    # Contacts and rocker made rigid (k_c = 1e12, J = 1e12): the string is pinned at 50 and 60 m, so its
    # frequencies are those of the three segments, n c / (2 l) for l = 50, 10, 40 m.
    L, S, mu = 100.0, 196200.0, 6.4
    c = math.sqrt(S / mu)
    system = dict(
        span=L,
        tension=S,
        mass_per_length=mu,
        contact_x=[50.0, 60.0],
        levers=[-5.0, 5.0],
        moment_arms=[-5.0, 5.0],
        contact_stiffness=1e12,
        inertia=1e12,
        geometric_stiffness=0.0,
    )
    roots = exact.rocker_swing_frequencies(12.0, points=40000, **system)
    segments = np.unique(np.round([n * c / (2 * seg) for seg in (50.0, 10.0, 40.0) for n in range(1, 60)], 9))
    segments = segments[segments < 12.0]
    assert len(roots) == len(segments)
    np.testing.assert_allclose(roots, segments, rtol=1e-6)


def test_rocker_swing_on_a_massless_rope_is_the_quasi_static_pendulum():
    # With a nearly massless rope the single root is sqrt(K / J) / 2 pi, K = a^2 (k1 + k2 - 2 k12) with the
    # rope's static stiffness at the contacts in series with the contact springs (the string's Green's
    # function inverted), minus the geometric stiffness.
    L, S, kc, J, Kg = 100.0, 196200.0, 1.0e6, 2400.0, 5000.0
    x = np.array([50.0, 60.0])
    compliance = np.array([[xi * (L - xj) / (S * L) if xi <= xj else xj * (L - xi) / (S * L) for xj in x] for xi in x])
    stiffness = np.linalg.inv(compliance + np.eye(2) / kc)
    lever = np.array([-5.0, 5.0])
    expected = math.sqrt((lever @ stiffness @ lever - Kg) / J) / (2 * math.pi)
    roots = exact.rocker_swing_frequencies(
        5.0,
        span=L,
        tension=S,
        mass_per_length=1e-9,
        contact_x=x,
        levers=lever,
        moment_arms=lever,
        contact_stiffness=kc,
        inertia=J,
        geometric_stiffness=Kg,
    )
    assert len(roots) == 1
    assert roots[0] == pytest.approx(expected, rel=1e-9)


def test_damped_supports_root_without_damping_is_real_and_rigid_in_the_limit():
    # c_c = 0, k_c = 1e12: a rope pinned at 50 and 60 m; the 50 m segment's first mode c / 100 is real.
    c = math.sqrt(S / MU)
    root = exact.damped_supports_root(2 * math.pi * 1.7, L, S, MU, [50.0, 60.0], 1e12, 0.0)
    assert abs(root.imag) < 1e-9
    assert root.real / (2 * math.pi) == pytest.approx(c / 100.0, rel=1e-7)  # k_c finite: 4e-9 off


def test_damped_supports_root_decays_more_with_more_damping():
    roots = [exact.damped_supports_root(2 * math.pi * 1.7, L, S, MU, [50.0, 60.0], 1e5, cd) for cd in (0.0, 1e3, 3e3)]
    assert abs(roots[0].imag) < 1e-9 and 0 < roots[1].imag < roots[2].imag


def test_the_normal_push_adds_its_horizontal_part_to_the_beam_moments():
    # The rope's push F (t, -1) on each roller, normal to the rope of slope t, against the vertical F (0, -1):
    # each beam's moment gains -(y - y_p) F t for its own rollers (r x f = (x - x_p) f_y - (y - y_p) f_x) and
    # -(y_c - y_p) times the horizontal load of each child's subtree at the child's pivot, by hand.
    pivot, radius, roller = (55.0, 0.0), 0.25, 40.0
    forces, slopes = np.array([1000.0, 2000.0, 1500.0, 500.0]), np.array([0.1, -0.05, 0.02, 0.2])
    levels = ((2.5, 0.3, 150.0), (1.0, 0.2, 40.0))
    angles = np.array([0.05, 0.12, -0.03])
    tops = exact.battery_tops(pivot, levels, radius, angles)
    base = exact.battery_moments(forces, pivot, levels, radius, roller, angles, G)
    pushed = exact.battery_moments(forces, pivot, levels, radius, roller, angles, G, slopes)
    c, s = math.cos(angles[0]), math.sin(angles[0])
    child_pivots = [(pivot[0] + c * x - s * 0.3, pivot[1] + s * x + c * 0.3) for x in (-2.5, 2.5)]
    pull = forces * slopes
    expected = [
        -sum((child_pivots[j][1] - pivot[1]) * pull[2 * j : 2 * j + 2].sum() for j in range(2)),
        *(-sum((tops[k, 1] - child_pivots[j][1]) * pull[k] for k in (2 * j, 2 * j + 1)) for j in range(2)),
    ]
    np.testing.assert_allclose(pushed - base, expected, rtol=1e-12)
    assert np.array_equal(exact.battery_moments(forces, pivot, levels, radius, roller, angles, G, 0 * slopes), base)
