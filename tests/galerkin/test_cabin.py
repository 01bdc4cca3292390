"""The oscillator cabin: a mass on the suspension spring riding the rope."""

import math

import numpy as np
from scipy.optimize import minimize_scalar

from galerkin.model import simulate
from ropeway_spec.scenario import load_scenario


def _frequency(t, y, low, high):
    """Frequency of the sinusoid in y(t) over a quadratic trend (least squares, the frequency by minimisation)."""

    def residual(f):
        w = 2 * math.pi * f
        basis = np.column_stack([np.cos(w * t), np.sin(w * t), np.ones_like(t), t, t * t])
        return float(np.sum((basis @ np.linalg.lstsq(basis, y, rcond=None)[0] - y) ** 2))

    return minimize_scalar(residual, bounds=(low, high), method="bounded", options={"xatol": 1e-9}).x


def test_the_cabin_bounces_at_the_suspension_frequency_on_a_stiff_rope():
    # Entering the bare string at 20 m/s, the cabin meets the rope's slope at the anchor and bounces on its
    # spring. With S = 1e11 N the rope under the cabin (stiffness S L / (x (L - x)) >= 1e12 N/m over the
    # first 10 m) and its inertia (first mode 620 Hz) leave the spring alone: the spring elongation rings at
    # sqrt(k / m) / (2 pi) = 7.958 Hz. Fitted over 0.5 s: measured 6e-5 low (the rope's series compliance
    # is at most 5e-5 of the frequency here); tolerance 2e-4.
    s = load_scenario(
        "bare-string", ["cabin.load=oscillator", "rope.tension=1e11", "simulation.duration=0.5", "galerkin.modes=32"]
    )
    r = simulate(s)
    elongation = r.cabin_y - r.rope_w_at_cabin
    assert np.ptp(elongation) > 1e-8  # it does bounce
    expected = math.sqrt(s.cabin.suspension_stiffness / s.cabin.mass) / (2 * math.pi)
    f = _frequency(r.t, elongation, 0.75 * expected, 1.25 * expected)
    print(f"bounce {f:.6f} Hz, sqrt(k/m)/(2 pi) = {expected:.6f} Hz")
    assert abs(f / expected - 1) < 2e-4
