"""Fits of free vibrations for the tests: the decay rate and frequencies a model's motion shows, measured
apart from the model (its own eigenvalues or damping matrices are not used)."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize_scalar

from ropeway_spec.scenario import load_scenario
from validation import exact
from validation.sections.exact import RELEASE


def decay_rate(t, y, rope, modes=12):
    """The common decay rate sigma of y(t) = e^(-sigma t) sum_n (a_n cos w_n t + b_n sin w_n t) + const with
    the damped frequencies w_n = sqrt(w0_n^2 - sigma^2) of the exact string (with EI): for each trial sigma
    the amplitudes are a linear least-squares fit; sigma minimises its residual."""
    t = t - t[0]
    w0 = (
        2
        * math.pi
        * exact.string_frequencies(
            np.arange(1, modes + 1), rope.span, rope.tension, rope.mass_per_length, rope.bending_stiffness
        )
    )

    def residual(sigma):
        wd = np.sqrt(w0**2 - sigma**2)
        env = np.exp(-sigma * t)[:, None]
        basis = np.column_stack([env * np.cos(np.outer(t, wd)), env * np.sin(np.outer(t, wd)), np.ones_like(t)])
        coef = np.linalg.lstsq(basis, y, rcond=None)[0]
        return float(np.sum((basis @ coef - y) ** 2))

    return minimize_scalar(residual, bounds=(0.0, 2.0), method="bounded", options={"xatol": 1e-7}).x


def free_decay(model_simulate, damping, overrides=()):
    """(fitted decay rate, c / (2 mu)) of the bare string's free vibration after a weight has left it at the
    right anchor (section 4's release: 96 m, probe at 37 m), with rope damping c."""
    s = load_scenario("bare-string", [f"rope.damping={damping}", "simulation.duration=3.5", *overrides]).with_values(
        **{k: v for k, v in RELEASE.items() if k != "simulation.duration"}
    )
    r = model_simulate(s)
    free = r.t >= (s.rope.span - s.cabin.position) / s.cabin.speed + 0.1
    return decay_rate(r.t[free], r.probe_w[free, 0], s.rope), damping / (2 * s.rope.mass_per_length)


def spectral_peaks(t, y, f_max, count):
    """The ``count`` largest local maxima of the Hann-windowed, 16x zero-padded spectrum of y below f_max:
    (frequencies in Hz ascending, their heights relative to the largest)."""
    n = 16 * len(t)
    spectrum = np.abs(np.fft.rfft((y - y.mean()) * np.hanning(len(y)), n))
    f = np.fft.rfftfreq(n, t[1] - t[0])
    peaks = [i for i in range(1, len(f) - 1) if spectrum[i - 1] < spectrum[i] > spectrum[i + 1] and f[i] < f_max]
    chosen = sorted(sorted(peaks, key=lambda i: -spectrum[i])[:count])
    return f[chosen], spectrum[chosen] / spectrum[chosen].max()


def rocker_swing(simulate, solve_static, overrides=(), f_max=6.0, count=6):
    """(fitted, heights, exact) of the rocker's free swing on the undamped reference rope: the fitted
    frequencies (Hz, ascending), their spectral heights (relative to the largest) and the exact ones (Hz).

    A 100 kg weight crosses at 40 m/s (no lift-off); after it has left, the rocker angle is fitted with
    ``count`` sinusoids started from its spectral peaks (validation.metrics.fit_frequencies), and the exact
    frequencies are the roots of validation.exact.rocker_swing_matrix linearised about the model's own
    static equilibrium without the cabin (contact points, forces, angle, the rope's mean slope there).
    """
    from validation.metrics import fit_frequencies

    s = load_scenario(
        "reference",
        [
            "rope.damping=0",
            "cabin.load=force",
            "cabin.mass=100",
            "cabin.speed=40",
            "simulation.duration=10",
            "simulation.output_step=0.005",
            *overrides,
        ],
    )
    sup, rope = s.support, s.rope
    st = solve_static(s.with_values(**{"cabin.load": "none"}))
    points = np.asarray(st.sheave_points).reshape(-1, 2)
    rel_x, rel_y = points[:, 0] - sup.pivot[0], points[:, 1] - sup.pivot[1]
    slope = np.interp(points[:, 0] + 0.5, st.x, st.w) - np.interp(points[:, 0] - 0.5, st.x, st.w)  # over 1 m
    weight = (sup.body_mass + 2 * sup.sheave_mass) * s.simulation.gravity
    roots = exact.rocker_swing_frequencies(
        f_max,
        span=rope.span,
        tension=rope.tension,
        mass_per_length=rope.mass_per_length,
        contact_x=points[:, 0],
        levers=rel_x + slope * rel_y,
        moment_arms=rel_x,
        contact_stiffness=sup.contact_stiffness,
        inertia=sup.pivot_inertia,
        geometric_stiffness=float(np.dot(st.sheave_forces, rel_y))
        + weight * sup.axle_height * math.cos(st.rocker_angle),
    )
    r = simulate(s)
    assert r.sheave_forces.min() > 0.3 * min(st.sheave_forces), "the swing stays in contact (linear)"
    free = r.t > rope.span / s.cabin.speed + 0.2
    t, angle = r.t[free], r.rocker_angle[free]
    guesses, heights = spectral_peaks(t, angle, f_max, count)
    return fit_frequencies(t, angle, guesses), heights, roots


def fit_damped(t, y, guesses):
    """(frequencies Hz, decay rates 1/s) of y(t) = const + sum_i e^(-sigma_i t) (a_i cos + b_i sin)(2 pi f_i t)
    by variable projection (the amplitudes a linear fit), from the guessed frequencies and no decay."""
    from scipy.optimize import least_squares

    t = np.asarray(t, dtype=float) - float(t[0])
    n = len(guesses)

    def basis(p):
        envelope, phase = np.exp(-np.outer(t, p[n:])), 2 * np.pi * np.outer(t, p[:n])
        return np.column_stack([np.ones_like(t), envelope * np.cos(phase), envelope * np.sin(phase)])

    def residual(p):
        b = basis(p)
        return b @ np.linalg.lstsq(b, y, rcond=None)[0] - y

    fit = least_squares(residual, np.concatenate([guesses, np.zeros(n)]), x_scale=0.01, xtol=1e-12, ftol=1e-14)
    return fit.x[:n], fit.x[n:]


def contact_decay(simulate, overrides=()):
    """(fitted f Hz, fitted sigma 1/s, exact f Hz, exact sigma 1/s) of the strongest component of the free
    vibration at 25 m of the undamped rope on level 1's two fixed sheaves with spring-dashpot contacts
    (k_c = 1e5 N/m, c_c = 3000 N s/m), after a light weight has crossed; the rope stays on both sheaves."""
    s = load_scenario(
        "level1",
        [
            "rope.damping=0",
            "support.contact_stiffness=1e5",
            "support.contact_damping=3000",
            "cabin.load=force",
            "cabin.mass=100",
            "cabin.position=0",
            "cabin.speed=40",
            "simulation.duration=8",
            "simulation.output_step=0.01",
            "output.probes=[25.0]",
            *overrides,
        ],
    )
    sup, rope = s.support, s.rope
    r = simulate(s)
    assert r.sheave_forces[r.t > 0.5].min() > 0, "the rope stays on the sheaves (the law is linear)"
    free = r.t > rope.span / s.cabin.speed + 0.2
    t, w = r.t[free], r.probe_w[free, 0]
    guesses, heights = spectral_peaks(t, w, 6.0, 5)
    f, sigma = fit_damped(t, w, guesses)
    i = int(np.argmax(heights))
    root = exact.damped_supports_root(
        2 * math.pi * f[i] + 1j * sigma[i],
        rope.span,
        rope.tension,
        rope.mass_per_length,
        sup.sheave_x,
        sup.contact_stiffness,
        sup.contact_damping,
    )
    return f[i], sigma[i], root.real / (2 * math.pi), root.imag
