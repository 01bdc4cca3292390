"""Exact solutions of the constant-tension string, the references of the tests
and of the report. The models never import this module.

Sign conventions as everywhere: w up positive, point loads P downward
positive, support (spring) forces upward positive.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def _green(x: np.ndarray, xi: float, span: float, tension: float) -> np.ndarray:
    """Deflection of a pinned string under a unit upward force at ``xi``, m/N."""
    x = np.asarray(x, dtype=float)
    return np.where(x <= xi, x * (span - xi), xi * (span - x)) / (tension * span)


def self_weight(x: np.ndarray, span: float, tension: float, mass_per_length: float, gravity: float) -> np.ndarray:
    """Parabolic sag of a pinned string under its own weight, m: mu g x (x - L) / (2 S)."""
    x = np.asarray(x, dtype=float)
    return mass_per_length * gravity * x * (x - span) / (2.0 * tension)


def string_static(
    x: np.ndarray,
    span: float,
    tension: float,
    mass_per_length: float,
    gravity: float,
    springs: Sequence[tuple[float, float, float]] = (),
    loads: Sequence[tuple[float, float]] = (),
) -> tuple[np.ndarray, np.ndarray]:
    """Static deflection of a pinned string with point supports and point loads.

    Solves S w'' = mu g + sum(P_p delta(x - x_p)) - sum(F_i delta(x - x_i)) with
    w(0) = w(L) = 0 exactly by superposing Green's functions.

    Args:
        x: points where w is wanted, m.
        springs: (x_i, y_i, k_i) point supports pushing up with
            F_i = k_i (y_i - w(x_i)); k_i = math.inf makes w(x_i) = y_i. All are
            taken to be in contact: the caller checks F_i >= 0.
        loads: (x_p, P) downward point forces, N.

    Returns:
        (w at x [m], support forces F_i [N]).
    """
    def free(at: np.ndarray) -> np.ndarray:
        w = self_weight(at, span, tension, mass_per_length, gravity)
        for xp, force in loads:
            w = w - force * _green(at, xp, span, tension)
        return w

    if springs:
        xs = np.array([s[0] for s in springs], dtype=float)
        ys = np.array([s[1] for s in springs], dtype=float)
        compliance = np.array([0.0 if math.isinf(s[2]) else 1.0 / s[2] for s in springs])
        influence = np.column_stack([_green(xs, xj, span, tension) for xj in xs])
        forces = np.linalg.solve(influence + np.diag(compliance), ys - free(xs))
    else:
        xs, forces = np.zeros(0), np.zeros(0)
    w = free(np.asarray(x, dtype=float))
    for xj, force in zip(xs, forces):
        w = w + force * _green(x, xj, span, tension)
    return w, forces


def string_frequencies(n: np.ndarray | int, span: float, tension: float, mass_per_length: float,
                       bending_stiffness: float = 0.0) -> np.ndarray:
    """Natural frequencies of a pinned string (optionally with EI), Hz.

    f_n = k_n sqrt((S + EI k_n^2) / mu) / (2 pi), k_n = n pi / L; for EI = 0
    this is n c / (2 L).
    """
    k = np.asarray(n, dtype=float) * math.pi / span
    return k * np.sqrt((tension + bending_stiffness * k**2) / mass_per_length) / (2.0 * math.pi)


def moving_force_modal(x: np.ndarray, t: np.ndarray, span: float, tension: float, mass_per_length: float,
                       force: float, speed: float, modes: int = 2000) -> np.ndarray:
    """Modal series for a constant downward force crossing a pinned string.

    The force enters at x = 0 at t = 0 onto the string at rest and moves at
    ``speed`` (below the wave speed); valid while speed * t <= L. Each mode
    obeys T'' + w_n^2 T = -(2 P / (mu L)) sin(W_n t), W_n = n pi v / L, from
    rest. Since W_n / w_n = v / c for every n, the truncated tail is summed in
    closed form for its quasi-static part, -P G(x, v t) / (1 - v^2/c^2) minus
    its first ``modes`` terms; what is left decays like 1 / modes^2.

    Returns:
        w, shape (len(t), len(x)), m.
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    x = np.atleast_1d(np.asarray(x, dtype=float))
    c = math.sqrt(tension / mass_per_length)
    amplification = 1.0 / (1.0 - (speed / c) ** 2)
    load_x = speed * t
    w = -force * amplification * np.array([_green(x, xp, span, tension) for xp in load_x])
    for start in range(1, modes + 1, 500):  # blocks keep the work arrays small
        n = np.arange(start, min(start + 500, modes + 1), dtype=float)
        omega, big_omega = n * math.pi * c / span, n * math.pi * speed / span
        amp = -2.0 * force / (mass_per_length * span) / (omega**2 - big_omega**2)
        modal = amp * (np.sin(np.outer(t, big_omega)) - big_omega / omega * np.sin(np.outer(t, omega)))
        quasi_static = amp * np.sin(np.outer(t, big_omega))  # the part the closed form already holds
        w += (modal - quasi_static) @ np.sin(np.outer(n, x) * math.pi / span)
    return w


def moving_force_under_load(t: np.ndarray, tension: float, mass_per_length: float, force: float,
                            speed: float) -> np.ndarray:
    """Exact deflection under a force entering a string at rest at x = 0, m.

    w(v t, t) = -P v t / (S (1 + v / c)), from the d'Alembert solution with the
    jump condition at the load; valid until the wave reflected at the far
    anchor returns to the load (:func:`first_reflection_time`).
    """
    c = math.sqrt(tension / mass_per_length)
    return -force * speed * np.asarray(t, dtype=float) / (tension * (1.0 + speed / c))


def first_reflection_time(span: float, tension: float, mass_per_length: float, speed: float) -> float:
    """Time when the front reflected at x = L meets the load, 2 L / (c + v), s."""
    return 2.0 * span / (math.sqrt(tension / mass_per_length) + speed)


def rocker_moment(sheave_forces: Sequence[float], sheave_points: np.ndarray, pivot: Sequence[float],
                  angle: float, axle_height: float, total_mass: float, gravity: float) -> float:
    """Moment about the pivot on the rocker, N m, counter-clockwise positive.

    The rope pushes each sheave down with its contact force F_i at the contact
    point x_i; the rocker's whole weight acts at its centre of mass, (0, d) in
    the rocker frame rotated by ``angle``. Zero at a static equilibrium.
    """
    levers = np.asarray(sheave_points, dtype=float).reshape(-1, 2)[:, 0] - pivot[0]
    rope_moment = -float(np.dot(levers, np.asarray(sheave_forces, dtype=float)))
    weight_moment = total_mass * gravity * axle_height * math.sin(angle)
    return rope_moment + weight_moment
