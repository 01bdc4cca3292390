"""Residual flexibility of the truncated modes (galerkin.residual) against exact string solutions."""

import math

import numpy as np
import pytest
from scipy.signal import butter, filtfilt

from galerkin.model import simulate, solve_static
from galerkin.modes import basis
from galerkin.residual import compliance, deflection
from ropeway_spec.scenario import load_scenario
from validation import exact

L, S, MU, G = 100.0, 196200.0, 6.4, 9.81
SPRINGS = [(50.0, 0.0, 1e6), (60.0, 0.0, 1e6)]  # level 1: the penalty springs k = contact_stiffness


def test_compliance_is_the_tail_of_the_string_series():
    # R(a, b) against the explicit tail sum_{N < n <= M} 2 sin sin / (S L k_n^2), M = 2e5:
    # what that sum leaves out is below 2 L / (pi^2 S M) = 5.2e-10 m/N (0.07 % of the
    # 8e-7 diagonal), so accept 6e-10 m/N absolute.
    modes = basis(load_scenario("bare-string", ["galerkin.modes=64"]))
    x = np.array([3.0, 25.0, 50.0, 50.4, 97.0])
    n = np.arange(65, 200_001, dtype=float)
    k = n * math.pi / L
    tail = (np.sin(np.outer(x, k)) * 2 / (S * L * k**2)) @ np.sin(np.outer(k, x))
    R = compliance(x, x, modes)
    assert np.allclose(R, R.T, rtol=0, atol=1e-20)
    assert np.max(np.abs(R - tail)) < 6e-10
    # the diagonal is about L / (pi^2 S N) = 8.1e-7 m/N away from the anchors
    assert R[1, 1] == pytest.approx(L / (math.pi**2 * S * 64), rel=0.05)


def test_deflection_of_a_point_force_is_the_exact_green_function():
    # Series of a point force's own modal response plus its residual part is
    # G(x, xi) F for any N: exact to rounding (1e-15 m/N scale, accept 1e-12 relative).
    modes = basis(load_scenario("bare-string", ["galerkin.modes=8", "rope.bending_stiffness=0"]))
    xi, force = np.array([31.0]), np.array([-1000.0])
    T = force[0] * modes.shapes(xi[0]) / modes.stiffness
    x = np.linspace(0.0, L, 401)
    w = deflection(modes, T, x, xi, force)
    ref = force[0] * exact._green(x, xi[0], L, S)  # noqa: SLF001
    assert np.max(np.abs(w - ref)) < 1e-12 * np.max(np.abs(ref))


def level1_static(modes, residual=True):
    st = solve_static(
        load_scenario(
            "level1",
            [
                "rope.bending_stiffness=0",
                f"galerkin.modes={modes}",
                f"galerkin.residual_flexibility={str(residual).lower()}",
            ],
        )
    )
    w_ref, f_ref = exact.string_static(st.x, L, S, MU, G, springs=SPRINGS, loads=[(25.0, 400 * G)])
    return st, w_ref, f_ref


@pytest.mark.parametrize("modes", [16, 64])
def test_static_level1_is_the_exact_string_solution(modes):
    # With the point forces' tails restored, only the self-weight's series is
    # truncated: a smooth load whose error is below mu g L^2 / (pi^3 S N^2)
    # (test_static.test_self_weight_sag): 4.0e-4 m at N = 16, 2.5e-5 m at N = 64
    # (measured 3.1e-4 and 1.9e-5, tests/galerkin/test_convergence.py). Accept the
    # bound at both N and 1e-4 relative at N = 64 under the cabin and for the
    # sheave forces (measured 2e-6 and 6e-6). A force error moves the rope through
    # k_c in series with the string (~2.4e4 N/m), so the forces are within
    # 2.4e4 * bound (measured 3e-4 relative at N = 16).
    st, w_ref, f_ref = level1_static(modes)
    at = np.flatnonzero(st.x == 25.0)[0]
    bound = MU * G * L**2 / (math.pi**3 * S * modes**2)
    print(
        f"N = {modes}: w under the cabin {st.w[at]:.7f} m (exact {w_ref[at]:.7f}), "
        f"forces {st.sheave_forces} (exact {f_ref})"
    )
    assert np.max(np.abs(st.w - w_ref)) < bound
    assert np.max(np.abs(st.sheave_forces - f_ref)) < 2.4e4 * bound
    if modes == 64:
        assert abs(st.w[at] / w_ref[at] - 1) < 1e-4
        assert np.max(np.abs(st.sheave_forces / f_ref - 1)) < 1e-4


def test_plain_series_is_first_order_off():
    # Without the correction the contact compliance misses R ~ L / (pi^2 S N):
    # 1.3 % under the cabin at N = 64 (the lead's prototype); it must be far worse
    # than the corrected one (more than 100x here, 2e-6 measured with the correction).
    st, w_ref, _ = level1_static(64, residual=False)
    at = np.flatnonzero(st.x == 25.0)[0]
    plain = abs(st.w[at] / w_ref[at] - 1)
    assert 0.005 < plain < 0.03


def test_moving_force_under_the_load_with_64_modes():
    # Bare string, the force entering at x = 0: before the first reflection the
    # exact deflection under the load is -P v t / (S (1 + v / c)). The residual part
    # is quasi-static while the tail modes respond to the moving load amplified by
    # 1 / (1 - v^2 / c^2) = 1.013, so 1.3 % of the 3 mm tail is left: accept 0.5 %
    # of the peak at 64 modes (the plain series is 1 % off, the 3 mm tail itself).
    speed, modes = 20.0, 64
    t_end = exact.first_reflection_time(L, S, MU, speed)
    sc = load_scenario(
        "bare-string",
        [
            "rope.bending_stiffness=0",
            f"galerkin.modes={modes}",
            f"simulation.duration={0.9 * t_end}",
            "galerkin.solver=DOP853",
            "galerkin.rtol=1e-8",
            "galerkin.atol=1e-11",
        ],
    )
    r = simulate(sc)
    ref = exact.moving_force_under_load(r.t, S, MU, 400 * G, speed)
    moving = r.rope_w_at_cabin - exact.self_weight(r.cabin_x, L, S, MU, G)
    error = np.max(np.abs(moving - ref)) / np.max(np.abs(ref))
    print(f"moving force under the load, N = {modes}: max error {error:.2e} of the peak")
    assert error < 5e-3


def filtered_sheave_forces(modes, residual):
    """Level 1 from 40 m for 1.2 s (the cabin crosses both sheaves): sheave forces
    through a 20 Hz zero-phase 4th-order Butterworth low-pass, N."""
    r = simulate(
        load_scenario(
            "level1",
            [
                "cabin.position=40",
                "simulation.duration=1.2",
                f"galerkin.modes={modes}",
                f"galerkin.residual_flexibility={str(residual).lower()}",
            ],
        )
    )
    b, a = butter(4, 20.0 / (0.5 / 0.002))
    return filtfilt(b, a, r.sheave_forces, axis=0)


def test_filtered_sheave_forces_converge_fast_in_modes():
    # Against the corrected N = 256 run (errors relative to the peak, both sheaves).
    # Measured: corrected 21, 16, 3.3, 1.0 % at N = 16..128 (order 1.6; N = 16
    # does not even reach 20 Hz, mode 16 is at 14 Hz), plain series 149, 58, 61,
    # 30 % (order 0.7, its N = 256 itself is 13 % off the converged forces per
    # the lead's prototype). Accept: corrected order > 1.2 and at least 0.5 above
    # the plain one, and the corrected N = 64 within 5 % and 5x better than plain.
    ref = filtered_sheave_forces(256, True)
    ns = np.array([16, 32, 64, 128])
    errors = {
        flag: [np.max(np.abs(filtered_sheave_forces(n, flag) - ref)) / np.max(np.abs(ref)) for n in ns]
        for flag in (True, False)
    }
    order = {flag: -float(np.polyfit(np.log(ns), np.log(e), 1)[0]) for flag, e in errors.items()}
    for flag in (True, False):
        print(
            f"residual flexibility {flag}: filtered force errors {', '.join(f'{e:.3g}' for e in errors[flag])}"
            f" -> observed order {order[flag]:.2f}"
        )
    assert order[True] > 1.2 and order[True] > order[False] + 0.5
    assert errors[True][2] < 0.05 and errors[True][2] < errors[False][2] / 5


@pytest.mark.parametrize(
    "name, overrides",
    [
        ("level1", ["cabin.load=force", "cabin.position=35", "simulation.duration=1.5", "galerkin.modes=32"]),
        ("level2", ["cabin.position=35", "simulation.duration=1.5", "galerkin.modes=32"]),
        ("reference", ["simulation.duration=1.0"]),
    ],
)
def test_modal_integrator_with_the_correction_matches_solve_ivp(name, overrides):
    # The modal integrator carries R and its time derivatives along the moving
    # points and splits its steps where the cabin passes a contact (R's kink);
    # DOP853 at rtol 1e-8 sees the same laws in the right-hand side. Its own
    # global error is a few hundred rtol (tests/galerkin/test_solvers.py); the
    # difference measured 1e-10..1.3e-7 of each peak: accept 1e-6 (100 rtol; ten
    # times tighter than what the issue asks, the accuracy of solve_ivp at 1e-6).
    fast = simulate(load_scenario(name, overrides))
    ref = simulate(
        load_scenario(name, overrides + ["galerkin.solver=DOP853", "galerkin.rtol=1e-8", "galerkin.atol=1e-11"])
    )
    assert fast.solver["solver"] == "modal" and fast.solver["residual_flexibility"]
    for key in ("sheave_forces", "probe_w", "cabin_force", "rope_w_at_cabin", "map_w"):
        a, b = getattr(fast, key), getattr(ref, key)
        error = np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)
        print(f"{name} {key}: modal against DOP853 {error:.2e}")
        assert error < 1e-6, key
