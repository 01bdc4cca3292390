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

A stepped horizontal tension H(x) (galerkin.horizontal_tension = "stepped",
:class:`TensionSteps`: constant between the sheaves, stepping at each) keeps the
stiffness diagonal in the coordinate xi(x) = integral_0^x S / H dx', in which
the string's tension is S (H w_x = S w_xi): the modes are sin(k_n xi), k_n =
n pi / xi(L), and the mass and the self-weight per unit of xi are mu H / S, so
M (and C = (c / mu) M) is a full matrix, E_g its load. Bending is taken as EI
k_n^4 about xi (its share of the stiffness a few 1e-3, H / S within a few %).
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
class TensionSteps:
    """A horizontal tension constant between steps: ``values[i]`` on ``breaks[i - 1] < x < breaks[i]``."""

    breaks: np.ndarray
    """(m,) x of the steps, increasing, m (the sheaves' contact points)."""
    values: np.ndarray
    """(m + 1,) H on each piece, left to right, N."""

    def at(self, x: np.ndarray) -> np.ndarray:
        """H at x, N (at a step the right side's; :meth:`ModalBasis.xi_slope` takes the mean there)."""
        return self.values[np.searchsorted(self.breaks, np.asarray(x, float), side="right")]

    def step_factors(self, tension: float) -> np.ndarray:
        """(m,) the mean of both sides' S / H at each step, 1: dxi/dx of the rope's mean slope at the sheave
        that steps it, wherever that sheave's contact point has moved to since (the beams turn: a factor
        taken by position would jump as a contact crosses its own step)."""
        return 0.5 * (tension / self.values[:-1] + tension / self.values[1:])

    def knots(self, span: float, tension: float) -> tuple[np.ndarray, np.ndarray]:
        """(x, xi) at the anchors and the steps, m: xi(x) = integral_0^x S / H is linear between them."""
        x = np.concatenate([[0.0], self.breaks, [span]])
        return x, np.concatenate([[0.0], np.cumsum(np.diff(x) * tension / self.values)])


@dataclass(frozen=True, eq=False)
class ModalBasis:
    """Modal matrices of N sine modes (arrays shape (N,): diagonal; with a stepped tension the mass is the
    full ``mass_matrix`` and ``mass``, ``damping`` its diagonal's)."""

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
    """Modal load of the self-weight -mu g, N (zero for even n with a constant tension)."""
    steps: TensionSteps | None = None
    """The stepped horizontal tension (None: S throughout, x the modes' coordinate)."""
    mass_matrix: np.ndarray | None = None
    """(N, N) with :attr:`steps`, kg (``mass`` is then its diagonal); None: diagonal ``mass``."""
    damping_ratio: float = 0.0
    """c / mu, 1/s: C = (c / mu) M with :attr:`steps`."""
    constants: RopeConstants | None = None
    """What :meth:`restepped` rebuilds the basis from."""
    rise: float = 0.0
    """h, the right anchor's height, m (the reference line of a stepped tension, :meth:`reference_knots`)."""

    def reference_knots(self) -> tuple[np.ndarray, np.ndarray]:
        """(x, y) of the line w is measured from with a stepped tension, m: y = h xi(x) / xi(L), straight in
        xi, so H y' is the same S h / xi(L) on every piece and the steps put no load on w (about the
        straight chord each step would push the rope by (h/L) dH)."""
        x, xi = self.xi_knots
        return x, self.rise * xi / xi[-1]

    def restepped(self, steps: TensionSteps) -> ModalBasis:
        """The same rope's basis with the tension ``steps``."""
        assert self.constants is not None
        return stepped_basis(self.span, self.tension, len(self.k), self.constants, steps, self.rise)

    @functools.cached_property
    def xi_knots(self) -> tuple[np.ndarray, np.ndarray]:
        """(x, xi) at the anchors and the steps, m: xi(x) is linear between them."""
        if self.steps is None:
            return np.array([0.0, self.span]), np.array([0.0, self.span])
        return self.steps.knots(self.span, self.tension)

    @functools.cached_property
    def contact_factors(self) -> np.ndarray | None:
        """Each sheave's dxi/dx, its own step's (TensionSteps.step_factors), in sheave order; None with a
        constant tension."""
        return None if self.steps is None else self.steps.step_factors(self.tension)

    @property
    def xi_span(self) -> float:
        """xi(L), m (L with a constant tension)."""
        return float(self.xi_knots[1][-1])

    def xi(self, x: np.ndarray | float) -> np.ndarray:
        """The modes' coordinate xi at x, m (x itself with a constant tension)."""
        if self.steps is None:
            return np.asarray(x, dtype=float)
        knots, values = self.xi_knots
        x = np.asarray(x, dtype=float)
        # linear beyond the anchors too (a point off the rope keeps its sine's sign, as with xi = x)
        inside = np.interp(x, knots, values)
        return inside + np.where(x > self.span, x - self.span, 0.0) + np.where(x < 0.0, x, 0.0)

    def xi_slope(self, x: np.ndarray | float) -> np.ndarray | float:
        """dxi/dx = S / H(x), 1 (1 with a constant tension; the mean of both sides at a step)."""
        if self.steps is None:
            return 1.0
        x = np.asarray(x, dtype=float)
        right = self.tension / self.steps.at(x)
        left = self.tension / self.steps.values[np.searchsorted(self.steps.breaks, x, side="left")]
        return 0.5 * (left + right)

    @functools.cached_property
    def inverse_mass(self) -> np.ndarray | None:
        """M^-1 with :attr:`steps`, 1/kg (None: diagonal)."""
        return None if self.mass_matrix is None else np.linalg.inv(self.mass_matrix)

    def accelerations(self, forces: np.ndarray) -> np.ndarray:
        """M^-1 Q for modal forces Q (..., N), m/s^2 (Q / mass with the diagonal M)."""
        if self.inverse_mass is None:
            return forces / self.mass
        return forces @ self.inverse_mass  # M is symmetric

    def damping_forces(self, rates: np.ndarray) -> np.ndarray:
        """C T' for modal rates (..., N), N."""
        if self.mass_matrix is None:
            return self.damping * rates
        return self.damping_ratio * (rates @ self.mass_matrix)

    def damping_block(self) -> np.ndarray:
        """C as an (N, N) matrix, N s/m."""
        if self.mass_matrix is None:
            return np.diag(self.damping)
        return self.damping_ratio * self.mass_matrix

    @functools.cached_property
    def inverse_string_stiffness(self) -> np.ndarray:
        """1 / (S k_n^2 xi(L) / 2), the string's modal compliances without bending, m/N (galerkin.residual)."""
        return 2.0 / (self.tension * self.k**2 * self.xi_span)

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
        x = self.xi(x)
        if x.size * self.k.size >= RECURRENCE_ENTRIES and self.k.size > 1:
            return sine_rows(self.k, x)
        return np.sin(np.multiply.outer(x, self.k))

    def slopes(self, x: np.ndarray | float, factor: np.ndarray | None = None) -> np.ndarray:
        """d/dx sin(k_n x) = k_n cos(k_n x), 1/m (times dxi/dx with a stepped tension: ``factor`` (x's shape)
        if given, else :meth:`xi_slope`)."""
        if self.steps is None:
            return self.k * np.cos(np.multiply.outer(np.asarray(x, dtype=float), self.k))
        scale = self.xi_slope(x) if factor is None else factor
        return np.asarray(scale)[..., None] * self.k * np.cos(np.multiply.outer(self.xi(x), self.k))

    def curvatures(self, x: np.ndarray | float) -> np.ndarray:
        """d2/dx2 sin(k_n x) = -k_n^2 sin(k_n x), 1/m^2 (constant tension only: the plain-series mass)."""
        return -(self.k**2) * self.shapes(x)

    def deflection(self, amplitudes: np.ndarray, x: np.ndarray) -> np.ndarray:
        """w at x for modal amplitudes of shape (N,) or (nt, N), m."""
        return amplitudes @ self.shapes(x).T


def basis(scenario: Scenario, steps: TensionSteps | None = None) -> ModalBasis:
    """The modal basis of a scenario with scenario.galerkin.modes modes (``steps``: a stepped tension)."""
    rope, n = scenario.rope, np.arange(1, scenario.galerkin.modes + 1, dtype=float)
    g = scenario.simulation.gravity
    mu = rope.mass_per_length * rope.chord_factor  # per horizontal metre (exactly mu when level)
    constants = RopeConstants(mu, g, rope.damping / rope.mass_per_length, rope.bending_stiffness)
    if steps is not None:
        return stepped_basis(rope.span, rope.tension, len(n), constants, steps, rope.right_height)
    k = n * np.pi / rope.span
    half = rope.span / 2.0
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
        constants=constants,
        rise=rope.right_height,
    )


@dataclass(frozen=True)
class RopeConstants:
    """What a basis is rebuilt from with other tension steps (:func:`stepped_basis`)."""

    mass_per_length: float
    """mu per horizontal metre, kg/m."""
    gravity: float
    """g, m/s^2."""
    damping_ratio: float
    """c / mu, 1/s."""
    bending_stiffness: float
    """EI, N m^2."""


def stepped_basis(
    span: float, tension: float, modes: int, c: RopeConstants, steps: TensionSteps, rise: float
) -> ModalBasis:
    """The basis about xi with the tension ``steps`` (module docstring): k_n = n pi / xi(L), the full mass
    matrix mu sum_i (H_i / S) integral sin(k_n xi) sin(k_m xi) dxi over each piece, closed form."""
    _, xi = steps.knots(span, tension)
    length = float(xi[-1])
    k = np.arange(1, modes + 1, dtype=float) * np.pi / length
    weights = c.mass_per_length * steps.values / tension  # mass per unit of xi on each piece, kg/m
    mass = np.zeros((modes, modes))
    load = np.zeros(modes)
    for i, w in enumerate(weights):
        mass += w * (_sine_products(k, xi[i + 1]) - _sine_products(k, xi[i]))
        load += w * (np.cos(k * xi[i]) - np.cos(k * xi[i + 1])) / k
    mass = 0.5 * (mass + mass.T)
    return ModalBasis(
        span=span,
        tension=tension,
        k=k,
        mass=np.diag(mass).copy(),
        stiffness=(tension * k**2 + c.bending_stiffness * k**4) * length / 2.0,
        damping=c.damping_ratio * np.diag(mass).copy(),
        gravity_load=-c.gravity * load,
        constants=c,
        steps=steps,
        mass_matrix=mass,
        damping_ratio=c.damping_ratio,
        rise=rise,
    )


def _sine_products(k: np.ndarray, xi: float) -> np.ndarray:
    """The antiderivative of sin(k_n s) sin(k_m s) at s = xi, (N, N)."""
    diff = k[:, None] - k[None, :]
    total = k[:, None] + k[None, :]
    safe = np.where(diff == 0.0, 1.0, diff)
    out = np.where(diff == 0.0, xi, np.sin(diff * xi) / safe) - np.sin(total * xi) / total
    return 0.5 * out
