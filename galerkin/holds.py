"""Exact one-step propagation of damped oscillators under a polynomial input.

For m q'' + c q' + k q = u(t) over one step of length h with u a polynomial
(the Hermite interpolant of u and its first L - 1 derivatives at both ends of
the step, degree 2L - 1), the end state is

    [q, v](h) = e^{A h} [q, v](0) + sum_j p_j J_j,   u(s) = sum_j p_j s^j / j!,
    J_j = integral_0^h e^{A s} b (h - s)^j / j! ds,

and with the two roots l1, l2 of m l^2 + c l + k the integrals are the
phi-functions of exponential integrators, h^{j+1} phi_{j+1}(l h). No
approximation enters here: the coefficients are exact for any h.
"""

from __future__ import annotations

import functools
import math

import numpy as np


def phi_functions(z: np.ndarray, count: int) -> np.ndarray:
    """phi_0..phi_count of complex z, shape (count + 1, len(z)).

    phi_0 = e^z, phi_{j+1}(z) = (phi_j(z) - 1/j!) / z; a Taylor series where
    |z| < 0.5 avoids the recurrence's cancellation.
    """
    z = np.asarray(z, dtype=complex)
    out = np.empty((count + 1, z.size), dtype=complex)
    small = np.abs(z) < 0.5
    zs = np.where(small, 0.0, z)
    out[0] = np.exp(z)
    for j in range(count):
        out[j + 1] = np.where(small, 0.0, (out[j] - 1.0 / math.factorial(j)) / np.where(small, 1.0, zs))
    if small.any():  # Taylor for the highest, then phi_j = z phi_{j+1} + 1/j! downward (stable)
        zz = z[small]
        top = np.zeros_like(zz)
        for i in range(23, -1, -1):
            top = top * zz + 1.0 / math.factorial(i + count)
        out[count, small] = top
        for j in range(count - 1, -1, -1):
            out[j, small] = zz * out[j + 1, small] + 1.0 / math.factorial(j)
    return out


@functools.lru_cache(maxsize=256)
def hermite_map(levels: int, h: float) -> np.ndarray:
    """Matrix taking end data [u0, u0', .., u1, u1', ..] to Taylor coefficients p_j (cached: do not modify)."""
    size = 2 * levels
    H = np.zeros((size, size))
    for i in range(levels):
        H[i, i] = 1.0  # u0^(i) = p_i
        for j in range(i, size):  # u1^(i) = sum_j p_j h^(j-i) / (j-i)!
            H[levels + i, j] = h ** (j - i) / math.factorial(j - i)
    return np.linalg.inv(H)


def propagators(
    mass: np.ndarray, damp: np.ndarray, stiff: np.ndarray, h: float, levels: int, span: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(E, Cq, Cv) for every oscillator, propagating over h.

    E, shape (4, n): q1 = E0 q0 + E1 v0 + ..., v1 = E2 q0 + E3 v0 + ...
    Cq, Cv, shape (2L, n): weights of the end data [u0^(0..L-1), u1^(0..L-1)]
    of the Hermite interpolant on [0, span] (span = h by default; span > h
    gives the state inside a step, for dense output).
    """
    count = 2 * levels
    J = np.zeros((2, count, len(mass)))
    E = np.zeros((4, len(mass)))
    rigid = (stiff == 0) & (damp == 0)
    if rigid.any():  # double integrator: l1 = l2 = 0
        E[:, rigid] = np.array([[1.0], [h], [0.0], [1.0]])
        for j in range(count):
            J[0, j, rigid] = h ** (j + 2) / math.factorial(j + 2) / mass[rigid]
            J[1, j, rigid] = h ** (j + 1) / math.factorial(j + 1) / mass[rigid]
    live = ~rigid
    if live.any():
        m, c, k = mass[live], damp[live], stiff[live]
        disc = (c**2 - 4 * m * k).astype(complex)
        tiny = np.abs(disc) < 1e-12 * (c**2 + 4 * m * np.abs(k))
        disc = np.where(tiny, 1e-12 * (c**2 + 4 * m * np.abs(k)), disc)  # critical damping: nudge
        root = np.sqrt(disc)
        l1, l2 = (-c + root) / (2 * m), (-c - root) / (2 * m)
        p1, p2 = phi_functions(l1 * h, count), phi_functions(l2 * h, count)
        d = l1 - l2
        e1, e2 = p1[0], p2[0]
        E[:, live] = np.real([(l1 * e2 - l2 * e1) / d, (e1 - e2) / d, l1 * l2 * (e2 - e1) / d, (l1 * e1 - l2 * e2) / d])
        for j in range(count):
            scale = h ** (j + 1) / m
            J[0, j, live] = np.real(scale * (p1[j + 1] - p2[j + 1]) / d)
            J[1, j, live] = np.real(scale * (l1 * p1[j + 1] - l2 * p2[j + 1]) / d)
    P = hermite_map(levels, h if span is None else span)
    return E, P.T @ J[0], P.T @ J[1]
