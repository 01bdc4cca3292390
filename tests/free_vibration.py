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
