"""The inertial "mass" cabin crossing the bare string, against the exact moving-mass solution.

The exact reference (validation.exact.moving_mass_under_load) holds until the
wave reflected at the far anchor returns, t_r = 2 L / (c + v) = 1.025 s at
20 m/s. Before the fix the plain series was 0.44 % off in the deflection at
128 modes, 1.2 % at 256 and diverged at 512 (the modal step ignored the mass),
and its force started at m g instead of 0: every bound below fails for it.
"""

import math

import numpy as np
import pytest

from galerkin.model import simulate
from ropeway_spec.scenario import load_scenario
from validation import exact, metrics, tolerances
from validation.filters import lowpass

L, S, MU, G = 100.0, 196200.0, 6.4, 9.81
#: Deflection under the mass, max error over its peak. Measured at 128 modes
#: (EI = 100 N m^2, 100-800 kg, 10-40 m/s) 0.008-0.018 %; the bound leaves 5x.
DEFLECTION_REL = 1e-3
#: 20 Hz filtered force: the convergence claim of the mass load (1 %), measured <= 0.33 %.
FORCE_REL = 0.01

_RUNS: dict = {}


def run(mass=400.0, speed=20.0, modes=128, solver="modal", duration=None, bending=100.0, residual=True):
    """A mass entering the bare string at x = 0 (cached per module: runs cost seconds)."""
    key = (mass, speed, modes, solver, duration, bending, residual)
    if key not in _RUNS:
        t_r = exact.first_reflection_time(L, S, MU, speed)
        sc = load_scenario(
            "bare-string",
            [
                "cabin.load=mass",
                "cabin.position=0",
                f"cabin.mass={mass}",
                f"cabin.speed={speed}",
                f"simulation.duration={duration or math.floor(t_r * 1000) / 1000}",
                "simulation.output_step=0.001",
                f"galerkin.modes={modes}",
                f"galerkin.solver={solver}",
                f"rope.bending_stiffness={bending}",
                f"galerkin.residual_flexibility={str(residual).lower()}",
            ],
        )
        _RUNS[key] = (sc, simulate(sc))
    return _RUNS[key]


def errors(sc, r) -> tuple[float, float]:
    """(deflection, filtered force) differences from the exact solution, as the report measures them."""
    w_check, f_check = metrics.moving_mass_checks("test", sc, r)
    return w_check.difference, f_check.difference


@pytest.mark.parametrize("mass, speed", [(400.0, 20.0), (800.0, 20.0), (400.0, 40.0), (100.0, 10.0)])
def test_the_default_resolution_matches_the_exact_solution(mass, speed):
    dw, df = errors(*run(mass, speed))
    assert dw < DEFLECTION_REL and df < FORCE_REL, (dw, df)


def test_solve_ivp_matches_the_exact_solution_and_the_modal_integrator():
    # The same 64-mode equations integrated twice (RK45 rtol 1e-6, modal order 8): measured
    # 1e-4 apart in w; both within the exact bounds (64 modes: 0.017 % in w).
    sc, r = run(modes=64, solver="RK45")
    dw, df = errors(sc, r)
    assert dw < DEFLECTION_REL and df < FORCE_REL, (dw, df)
    _, m = run(modes=64)
    for a, b in ((r.rope_w_at_cabin, m.rope_w_at_cabin), (r.cabin_force, m.cabin_force)):
        assert np.max(np.abs(a - b)) < tolerances.SOLVER_REL * np.max(np.abs(b))


@pytest.mark.parametrize(
    "modes, solver, duration",
    [
        (512, "modal", None),
        pytest.param(1024, "modal", None, marks=pytest.mark.slow),  # 20-40 s: with the slow tests
        (512, "RK45", 0.3),
        (1024, "RK45", 0.15),
    ],
)
def test_stable_and_converging_at_many_modes(modes, solver, duration):
    # EI = 0: the exact string exactly (with EI = 100 N m^2 the modes above ~500 feel the
    # bending, 0.03 % in w at 1024 modes). Measured w 0.0015 % (512), 0.0008 % (1024), first
    # order in 1/N; filtered force 0.12 %, 0.06 % (modal, the whole run). The unfixed series
    # reached w = +0.88 m at 0.05 s at 512 modes. solve_ivp over a shorter run: it steps
    # against the highest mode, 1024 modes take minutes for the whole crossing.
    sc, r = run(modes=modes, solver=solver, duration=duration, bending=0.0)
    keep, w, _ = metrics.moving_mass_reference(sc, r)
    assert np.max(np.abs(r.rope_w_at_cabin[keep] - w)) < 2e-4 * np.max(np.abs(w))
    if duration is None:
        assert errors(sc, r)[1] < 0.2 * FORCE_REL


def test_128_modes_agree_with_512_within_one_percent():
    # The convergence target on the mass itself; measured 0.010 % (w), 0.19 % (filtered force).
    (_, a), (_, b) = run(modes=128), run(modes=512)
    assert np.max(np.abs(a.rope_w_at_cabin - b.rope_w_at_cabin)) < 0.01 * np.max(np.abs(b.rope_w_at_cabin))
    fa, fb = lowpass(a.t, a.cabin_force), lowpass(b.t, b.cabin_force)
    assert np.max(np.abs(fa - fb)) < 0.01 * np.max(np.abs(fb))


def test_the_force_is_the_mass_times_its_acceleration_plus_weight():
    # F = m (g + d^2 w_p / dt^2) along the path, from the written outputs alone: second
    # differences of the deflection under the mass at 1 ms (truncation (h^2 / 12) w'''' ~
    # 1e-4 g here). 1 % of m g; a model with the force off by the tail's share fails it.
    sc, r = run()
    w, F, h = r.rope_w_at_cabin, r.cabin_force, 1e-3
    acc = (w[2:] - 2 * w[1:-1] + w[:-2]) / h**2
    assert np.max(np.abs(F[1:-1] - sc.cabin.mass * (G + acc))) < 0.01 * sc.cabin.mass * G


def test_the_plain_series_is_stable_at_512_modes():
    # Residual flexibility off: the consistent mass matrix on the plain series, with the step
    # against its highest mode. It converges first order (measured 0.13 % in w at 512 modes);
    # its force starts at m g_eff (a boundary layer of about L / (N v)), so only w is held.
    sc, r = run(modes=512, residual=False, bending=0.0)
    keep, w, _ = metrics.moving_mass_reference(sc, r)
    assert np.max(np.abs(r.rope_w_at_cabin[keep] - w)) < 3e-3 * np.max(np.abs(w))


@pytest.mark.slow
def test_reference_scenario_mass_load_128_modes_agree_with_512():
    # The reference rocker with a mass cabin: measured 0.045 % (w under the mass), 0.75 / 0.82 %
    # (filtered sheave forces) over the checked window; the target is 1 %.
    runs = [simulate(load_scenario("reference", ["cabin.load=mass", f"galerkin.modes={n}"])) for n in (128, 512)]
    a, b = runs
    keep = b.cabin_x <= b.static.x[-1] - tolerances.ANCHOR_EXCLUSION_M  # the checked window
    w_a, w_b = a.rope_w_at_cabin[keep], b.rope_w_at_cabin[keep]
    assert np.max(np.abs(w_a - w_b)) < 0.01 * np.max(np.abs(w_b))
    for j in range(b.sheave_forces.shape[1]):
        fa, fb = (lowpass(r.t, r.sheave_forces[:, j])[keep] for r in runs)
        assert np.max(np.abs(fa - fb)) < 0.01 * np.max(np.abs(fb)), j
