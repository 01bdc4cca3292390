"""The sine-mode basis of the pinned rope: shapes, modal matrices, loads.

w(x, t) = sum_n T_n(t) sin(n pi x / L), n = 1..N. With these shapes the mass,
stiffness and damping matrices are diagonal:

    M = mu L / 2 I,
    K = (S k_n^2 + EI k_n^4) L / 2,   k_n = n pi / L,
    C = c L / 2 I                     (c: distributed viscous damping, N s/m^2),

and a point force F (up) at x enters as F sin(k_n x). The tension S is the
same constant for both right anchors ("fixed" and "counterweight"): this
formulation does not model the rope's axial elasticity (the multibody one
does), so the anchor type does not change it.

On an inclined chord (rope.right_height h) the modes are about the chord:
w_abs = h x / L + w, the chord a static shift of w (galerkin.supports measures
the sheave heights above it, galerkin.model adds it back to every output).
mu and c are per metre of rope, so per horizontal metre mu sqrt(1 + (h/L)^2)
and c sqrt(1 + (h/L)^2) (rope.chord_factor) take their place in M, C and E_g.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ropeway_spec.scenario import Scenario

#: Entries (points times modes) from which ModalBasis.shapes takes the recurrence.
RECURRENCE_ENTRIES = 20_000
#: Modes between exact sine and cosine evaluations in :func:`sine_rows`.
ANCHOR = 32


def sine_rows(k: np.ndarray, x: np.ndarray) -> np.ndarray:
    """sin(k_n x), shape (*x.shape, N), for k_n = n k_1, 1/m and x in m.

    The rotation sin((n + 1) a) = sin(n a) cos(a) + cos(n a) sin(a) (and its
    cosine) vectorised over the points, re-anchored on exact values every
    ANCHOR modes: 1e-14 relative, about a twentieth of the cost of the sines.
    """
    out = np.empty((k.size, *x.shape))  # mode-major while filling, one transpose at the end
    step = k[0] * x
    cs, sn = np.cos(step), np.sin(step)
    s = c = step
    for i in range(k.size):
        if i % ANCHOR == 0:
            arg = k[i] * x
            s, c = np.sin(arg), np.cos(arg)
        else:
            s, c = s * cs + c * sn, c * cs - s * sn
        out[i] = s
    return np.ascontiguousarray(np.moveaxis(out, 0, -1))


@dataclass(frozen=True, eq=False)
class ModalBasis:
    """Diagonal modal matrices of N sine modes (all arrays shape (N,))."""

    span: float
    """L, m."""
    tension: float
    """S, N (the string's tail compliance, galerkin.residual)."""
    k: np.ndarray
    """Wavenumbers n pi / L, 1/m."""
    mass: np.ndarray
    """Modal masses mu L / 2, kg."""
    stiffness: np.ndarray
    """Modal stiffnesses (S k^2 + EI k^4) L / 2, N/m."""
    damping: np.ndarray
    """Modal damping c L / 2, N s/m."""
    gravity_load: np.ndarray
    """Modal load of the self-weight -mu g, N (zero for even n)."""

    @functools.cached_property
    def inverse_string_stiffness(self) -> np.ndarray:
        """1 / (S k_n^2 L / 2), the string's modal compliances without bending, m/N (galerkin.residual)."""
        return 2.0 / (self.tension * self.k**2 * self.span)

    @property
    def omega(self) -> np.ndarray:
        """Undamped natural circular frequencies, rad/s."""
        return np.sqrt(self.stiffness / self.mass)

    def shapes(self, x: np.ndarray | float) -> np.ndarray:
        """sin(k_n x), shape (len(x), N) (or (N,) for a scalar x).

        Many points at once (output signals over a run) take the rotation
        recurrence of :func:`sine_rows` (k_n = n k_1; 1e-14 relative), a
        handful (a right-hand side) the sine itself.
        """
        x = np.asarray(x, dtype=float)
        if x.size * self.k.size >= RECURRENCE_ENTRIES and self.k.size > 1:
            return sine_rows(self.k, x)
        return np.sin(np.multiply.outer(x, self.k))

    def slopes(self, x: np.ndarray | float) -> np.ndarray:
        """d/dx sin(k_n x) = k_n cos(k_n x), 1/m."""
        return self.k * np.cos(np.multiply.outer(np.asarray(x, dtype=float), self.k))

    def curvatures(self, x: np.ndarray | float) -> np.ndarray:
        """d2/dx2 sin(k_n x) = -k_n^2 sin(k_n x), 1/m^2."""
        return -(self.k**2) * self.shapes(x)

    def deflection(self, amplitudes: np.ndarray, x: np.ndarray) -> np.ndarray:
        """w at x for modal amplitudes of shape (N,) or (nt, N), m."""
        return amplitudes @ self.shapes(x).T


def basis(scenario: Scenario) -> ModalBasis:
    """The modal basis of a scenario with scenario.galerkin.modes modes."""
    rope, n = scenario.rope, np.arange(1, scenario.galerkin.modes + 1, dtype=float)
    k = n * np.pi / rope.span
    half = rope.span / 2.0
    g = scenario.simulation.gravity
    mu = rope.mass_per_length * rope.chord_factor  # per horizontal metre (exactly mu when level)
    # integral_0^L sin(k x) dx = (1 - cos(n pi)) / k: 2 / k for odd n, 0 for even n
    gravity_load = -mu * g * (1.0 - np.cos(n * np.pi)) / k
    return ModalBasis(
        span=rope.span,
        tension=rope.tension,
        k=k,
        mass=np.full_like(k, mu * half),
        stiffness=(rope.tension * k**2 + rope.bending_stiffness * k**4) * half,
        damping=np.full_like(k, rope.damping * rope.chord_factor * half),
        gravity_load=gravity_load,
    )
