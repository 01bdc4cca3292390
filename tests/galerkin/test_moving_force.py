"""The bare string under a moving force: the modal solution and the exact early-time deflection."""

import math

import numpy as np

from galerkin.model import simulate
from ropeway_spec.scenario import load_scenario
from validation import exact

L, S, MU, G = 100.0, 196200.0, 6.4, 9.81
P, V = 400 * G, 20.0
C = math.sqrt(S / MU)


def run(modes, duration, solver="DOP853", rtol=1e-8, residual=True):
    sc = load_scenario(
        "bare-string",
        [
            "rope.bending_stiffness=0",
            f"galerkin.modes={modes}",
            f"simulation.duration={duration}",
            f"galerkin.solver={solver}",
            f"galerkin.rtol={rtol}",
            f"galerkin.atol={rtol * 1e-3}",
            f"galerkin.residual_flexibility={str(residual).lower()}",
        ],
    )
    return simulate(sc)


def truncated_modal(x, t, modes):
    """The N-mode series itself: exact.moving_force_modal minus its closed-form quasi-static tail beyond N."""
    full = exact.moving_force_modal(x, t, L, S, MU, P, V, modes=modes)
    amp = 1.0 / (1.0 - (V / C) ** 2)
    n = np.arange(1, modes + 1)
    k = n * math.pi / L
    head = (2.0 / (S * L * k**2)) * np.sin(np.outer(V * t, k)) @ np.sin(np.outer(k, x))
    whole = np.array([np.where(x <= xp, x * (L - xp), xp * (L - x)) / (S * L) for xp in V * t])
    return full + P * amp * (whole - head)


def test_moving_force_matches_the_modal_solution_of_the_same_modes():
    # Same N = 32 undamped modes as the closed-form series: the only differences are
    # the integrator's (rtol 1e-8) and the self-weight (the system is linear: the
    # state at t = 0, the load at x = 0 projecting to nothing, is the self-weight of
    # the same modes). Measured 2e-10 m; accept 1e-8 m (1e-8 relative to the ~1 m
    # scale: rtol 1e-8 per step, accumulated over ~1000 steps, stays below that).
    # The plain series (galerkin.residual_flexibility = false) is what the closed form sums.
    r = run(32, 2.0, residual=False)
    moving = r.map_w - r.map_w[0]
    ref = truncated_modal(r.map_x, r.t, 32)
    assert np.max(np.abs(moving - ref)) < 1e-8


def test_exact_deflection_under_the_load_before_the_first_reflection():
    # Before the wave reflected at x = L returns (t < 2 L / (c + v) = 1.03 s) the
    # deflection under the load is -P v t / (S (1 + v / c)). The series converges
    # at the kink like 1/N: with N = 128 the tail bound is P 2 L / (pi^2 S N) = 3.2 mm.
    modes = 128
    t_end = exact.first_reflection_time(L, S, MU, V)
    r = run(modes, 0.9 * t_end, rtol=1e-7)
    ref = exact.moving_force_under_load(r.t, S, MU, P, V)
    moving = r.rope_w_at_cabin - np.interp(r.cabin_x, r.static.x, r.static.w)
    bound = P * 2 * L / (math.pi**2 * S * modes)
    assert np.max(np.abs(moving - ref)) < bound
    # and the deflection really is the travelling-load value, not the static one:
    static_like = -P * exact._green(r.cabin_x[-1], r.cabin_x[-1], L, S)  # noqa: SLF001
    assert abs(moving[-1] - ref[-1]) < 0.2 * abs(ref[-1] - static_like)


def test_cabin_leaves_at_the_right_anchor():
    # After x_p = L (t = 5 s at 20 m/s) the cabin exerts nothing and the convention
    # values hold: cabin_x = L, rope_w_at_cabin = 0, cabin_force = 0, cabin_y = 0.
    sc = load_scenario("bare-string", ["galerkin.modes=16", "cabin.position=90", "simulation.duration=0.8"])
    r = simulate(sc)
    after = r.t >= 0.5
    assert np.all(r.cabin_x[after] == L)
    assert np.all(r.rope_w_at_cabin[after] == 0) and np.all(r.cabin_force[after] == 0)
    assert np.all(r.cabin_y[after] == 0)
    assert np.all(r.cabin_force[~after] == P)
