"""The "modal" integrator: exact oscillator propagation, its order and its agreement with solve_ivp."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from galerkin.holds import propagators
from galerkin.integrators import INTEGRATORS
from galerkin.modal import run_modal
from galerkin.model import simulate
from galerkin.static import solve as static_solve
from galerkin.system import build
from ropeway_spec.results import output_times
from ropeway_spec.scenario import load_scenario


def test_hold_coefficients_are_exact():
    # Against the matrix exponential of the oscillator augmented by a polynomial
    # input: light and heavy damping, negative and zero stiffness; rounding only (1e-12).
    mass = np.array([320.0, 40.0, 2420.0, 400.0, 320.0])
    damp = np.array([50.0, 0.0, 0.0, 0.0, 5e4])
    stiff = np.array([1e5, 2e5, -680.0, 0.0, 1e3])
    h, rng = 2e-3, np.random.default_rng(1)
    for levels in (1, 2, 4):
        E, Cq, Cv = propagators(mass, damp, stiff, h, levels)
        degree = 2 * levels - 1
        for i in range(len(mass)):
            poly = np.polynomial.Polynomial(rng.normal(size=degree + 1) * 10.0 ** (2 * np.arange(degree + 1)))
            data = [poly.deriv(d)(0.0) for d in range(levels)] + [poly.deriv(d)(h) for d in range(levels)]
            A = np.zeros((degree + 3, degree + 3))
            A[0, 1], A[1, 0], A[1, 1], A[1, 2] = 1, -stiff[i] / mass[i], -damp[i] / mass[i], 1 / mass[i]
            for j in range(degree):
                A[2 + j, 3 + j] = 1
            x0 = np.concatenate([[0.3, -2.0], [poly.deriv(j)(0.0) for j in range(degree + 1)]])
            x1 = expm(A * h) @ x0
            q1 = E[0, i] * 0.3 + E[1, i] * -2.0 + Cq[:, i] @ data
            v1 = E[2, i] * 0.3 + E[3, i] * -2.0 + Cv[:, i] @ data
            assert abs(q1 - x1[0]) < 1e-12 * abs(x1[0]) and abs(v1 - x1[1]) < 1e-12 * abs(x1[1])


def states(name, overrides, integrator, levels=None, step=None):
    """Integrated states of a scenario with one integrator (levels/step for the modal one)."""
    sc = load_scenario(name, overrides + ([f"galerkin.step={step}"] if step else []))
    system = build(sc)
    st = static_solve(system)
    y0 = np.concatenate([st.T, st.z, np.zeros(system.n + system.nz)])
    t = output_times(sc)
    if integrator == "modal":
        return run_modal(system, y0, t, sc.galerkin, None, levels=levels)
    return INTEGRATORS[integrator](
        system, y0, t, sc.galerkin.__class__(modes=sc.galerkin.modes, solver="DOP853", rtol=1e-12, atol=1e-15), None
    )


def relative_error(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def test_order_is_twice_the_hold_levels():
    # Bare string with the oscillator cabin (no contact events): the hold of L
    # derivative levels is of order 2L. Fit over h = 2 ms and 1 ms; accept 90 %.
    # The default (4 levels, the README's order 8) over 4 ms and 2 ms: at 1 ms its
    # error (5e-13) reaches the DOP853 reference's; measured 2.4e-8 and 1.2e-10,
    # order 7.7.
    overrides = ["cabin.load=oscillator", "galerkin.modes=16", "simulation.duration=1.0"]
    ref, _ = states("bare-string", overrides, "DOP853")
    from galerkin.modal import LEVELS

    assert LEVELS == 4  # the default is the order-8 hold
    for levels, steps in ((1, (2e-3, 1e-3)), (2, (2e-3, 1e-3)), (3, (2e-3, 1e-3)), (4, (4e-3, 2e-3))):
        errors = [relative_error(states("bare-string", overrides, "modal", levels, h)[0], ref) for h in steps]
        order = math.log2(errors[0] / errors[1])
        print(f"hold levels {levels}: errors {errors[0]:.2e}, {errors[1]:.2e} -> observed order {order:.2f}")
        assert order > 0.9 * 2 * levels


@pytest.mark.parametrize(
    "name, load",
    [
        ("level1", "oscillator"),
        ("level1", "mass"),
        pytest.param("level3", "oscillator", marks=pytest.mark.slow),  # 20-40 s (the rocker's solve_ivp run)
    ],
)
def test_default_modal_matches_solve_ivp(name, load):
    # Default settings (order 8, the step chosen by galerkin.modal.step_length)
    # against DOP853 at rtol 1e-12, 32 modes for 1.5 s from 35 m, crossing the
    # sheaves with lift-off: solve_ivp(RK45) at rtol 1e-6 is 1e-5..5e-5 off here
    # (signals relative to their peaks); the modal integrator must do no worse.
    base = ["galerkin.modes=32", "simulation.duration=1.5", "cabin.position=35", f"cabin.load={load}"]
    ref = simulate(load_scenario(name, base + ["galerkin.solver=DOP853", "galerkin.rtol=1e-12", "galerkin.atol=1e-15"]))
    fast = simulate(load_scenario(name, base))
    assert fast.solver["solver"] == "modal"
    for a, b in (
        (fast.sheave_forces, ref.sheave_forces),
        (fast.probe_w, ref.probe_w),
        (fast.cabin_force, ref.cabin_force),
        (fast.rope_w_at_cabin, ref.rope_w_at_cabin),
    ):
        assert relative_error(a, b) < 1e-5


@pytest.mark.slow
def test_reference_scenario_modal_against_solve_ivp():
    # The benchmark case itself: 64 modes, rocker, oscillator cabin over the whole
    # span, 5 s. Each signal of the default modal run within 1e-4 of its peak from
    # DOP853 at rtol 1e-11, and within 3x the error of RK45 at rtol 1e-6.
    bench = ["galerkin.modes=64"]  # the benchmark setting (the reference runs 128)
    ref = simulate(
        load_scenario("reference", [*bench, "galerkin.solver=DOP853", "galerkin.rtol=1e-11", "galerkin.atol=1e-14"])
    )
    fast = simulate(load_scenario("reference", bench))
    rk = simulate(load_scenario("reference", [*bench, "galerkin.solver=RK45"]))
    for name in ("sheave_forces", "probe_w", "cabin_force", "rope_w_at_cabin", "rocker_angle", "cabin_y"):
        e_fast = relative_error(getattr(fast, name), getattr(ref, name))
        e_rk = relative_error(getattr(rk, name), getattr(ref, name))
        print(f"{name}: modal {e_fast:.2e}, RK45 rtol 1e-6 {e_rk:.2e}")
        assert e_fast < 1e-4 and e_fast < 3 * e_rk
