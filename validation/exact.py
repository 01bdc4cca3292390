"""Exact solutions of the taut string (constant horizontal tension, or stepped at the sheaves),
the references of the tests and of the report. The models never import this module.

Sign conventions as everywhere: w up positive, point loads P downward
positive, support (spring) forces upward positive.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import BarycentricInterpolator
from scipy.optimize import root
from scipy.special import j1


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
            taken to be in contact: the caller checks F_i >= 0. A hold-down
            roller (over the rope, pushing it down) is the same spring at its
            bottom y_i, in contact while F_i <= 0.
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


def inclined_self_weight(
    x: np.ndarray, span: float, height: float, tension: float, mass_per_length: float, gravity: float
) -> np.ndarray:
    """Absolute height of a string on an inclined chord from (0, 0) to (L, h) under its own weight, m.

    With the horizontal tension S constant and the weight mu g per metre of rope,
    i.e. q = mu g sqrt(1 + (h/L)^2) per horizontal metre (taut string, rope length
    per horizontal metre taken as the chord's), S y'' = q gives the parabola about
    the chord: y = h x / L + q x (x - L) / (2 S). Its sag below the chord is
    q L^2 / (8 S) at mid-span.
    """
    x = np.asarray(x, dtype=float)
    q = mass_per_length * gravity * math.hypot(1.0, height / span)
    return height * x / span + q * x * (x - span) / (2.0 * tension)


def inclined_string_static(
    x: np.ndarray,
    span: float,
    height: float,
    tension: float,
    mass_per_length: float,
    gravity: float,
    springs: Sequence[tuple[float, float, float]] = (),
    loads: Sequence[tuple[float, float]] = (),
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`string_static` on an inclined chord from (0, 0) to (L, h): absolute heights, m, and support forces, N.

    The string polygon about the chord: S y'' = q + sum P delta - sum F delta with
    y(0) = 0, y(L) = h, q = mu g sqrt(1 + (h/L)^2) the weight per horizontal metre;
    y - h x / L is the level string's deflection with every support height
    (``springs``: (x_i, y_i, k_i), y_i absolute) measured from the chord.
    """
    chord = height / span
    level = [(xs, ys - chord * xs, k) for xs, ys, k in springs]
    weight = mass_per_length * math.hypot(1.0, chord)
    w, forces = string_static(x, span, tension, weight, gravity, level, loads)
    return w + chord * np.asarray(x, dtype=float), forces


# -- the string with a stepped horizontal tension ---------------------------------------------
#
# Over frictionless rollers a rope keeps the magnitude of its tension, so its horizontal
# part H steps at every roller by the horizontal part of the roller's push: with the push
# F (-t, 1) on the rope (F its vertical part, up +, t the rope's mean slope there)
# H_right - H_left = F t. Between the steps (H y')' = q - sum F_j delta(x - x_j) holds with H
# constant, so with R(x) = int_0^x ds / H the Green's function of the pinned string is
# R(x<) (R_L - R(x>)) / R_L (x< (L - x>) / (H L) for constant H); the chord h R(x) / R_L is
# no longer straight: on the line h x / L each step of H is a point force h / L times it.


@dataclass(frozen=True)
class SteppedTension:
    """A horizontal tension piecewise constant between ``knots`` (m, ascending, inside the span):
    ``values`` (N) on the len(knots) + 1 pieces, left to right."""

    knots: np.ndarray
    values: np.ndarray

    def _clipped(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lo, min(max(x, lo), hi)) of every piece, shape (len(x), pieces); the last piece runs on to infinity."""
        lo = np.concatenate([[0.0], self.knots])
        hi = np.concatenate([self.knots, [np.inf]])
        x = np.asarray(x, dtype=float)[..., None]
        return lo, np.clip(x, lo, hi)

    def reach(self, x: np.ndarray) -> np.ndarray:
        """R(x) = int_0^x ds / H(s), m/N."""
        lo, b = self._clipped(x)
        return ((b - lo) / self.values).sum(axis=-1)

    def first_moment(self, x: np.ndarray) -> np.ndarray:
        """int_0^x s ds / H(s), m^2/N."""
        lo, b = self._clipped(x)
        return ((b**2 - lo**2) / (2.0 * self.values)).sum(axis=-1)

    def at(self, x: np.ndarray, right: bool) -> np.ndarray:
        """H at x, N: at a knot the value on its right (``right``) or on its left."""
        return self.values[np.searchsorted(self.knots, x, side="right" if right else "left")]


def constant_tension(tension: float) -> SteppedTension:
    """The constant horizontal tension S as a :class:`SteppedTension` without steps."""
    return SteppedTension(np.zeros(0), np.array([float(tension)]))


def _stepped_green(x: np.ndarray, xi: float, reach_l: float, tension: SteppedTension) -> np.ndarray:
    """Deflection of the pinned stepped string under a unit upward force at ``xi``, m/N."""
    r, r_xi = tension.reach(x), float(tension.reach(np.array([xi]))[0])
    return np.where(np.asarray(x) <= xi, r * (reach_l - r_xi), r_xi * (reach_l - r)) / reach_l


def stepped_string_static(
    x: np.ndarray,
    span: float,
    height: float,
    tension: SteppedTension,
    mass_per_length: float,
    gravity: float,
    springs: Sequence[tuple[float, float, float]] = (),
    loads: Sequence[tuple[float, float]] = (),
) -> tuple[np.ndarray, np.ndarray, Callable[[np.ndarray, bool], np.ndarray]]:
    """:func:`inclined_string_static` with the horizontal tension ``tension`` (piecewise constant).

    (H y')' = q + sum P delta - sum F delta, y(0) = 0, y(L) = h, q = mu g sqrt(1 + (h/L)^2)
    per horizontal metre; ``springs`` (x_i, y_i absolute, k_i) and ``loads`` (x_p, P down) as there.

    Returns:
        (absolute heights at x [m], support forces [N], slope(at, right): the slope dy/dx at the
        points ``at`` from their right (True) or left side).
    """
    q = mass_per_length * gravity * math.hypot(1.0, height / span)
    reach_l, moment_l = float(tension.reach(np.array([span]))[0]), float(tension.first_moment(np.array([span]))[0])

    def free(at: np.ndarray) -> np.ndarray:
        r = tension.reach(at)
        w = height * r / reach_l + q * (tension.first_moment(at) - moment_l * r / reach_l)
        for xp, force in loads:
            w = w - force * _stepped_green(at, xp, reach_l, tension)
        return w

    xs = np.array([s[0] for s in springs], dtype=float)
    forces = np.zeros(0)
    if springs:
        ys = np.array([s[1] for s in springs], dtype=float)
        compliance = np.array([0.0 if math.isinf(s[2]) else 1.0 / s[2] for s in springs])
        influence = np.column_stack([_stepped_green(xs, xj, reach_l, tension) for xj in xs])
        forces = np.linalg.solve(influence + np.diag(compliance), ys - free(xs))
    w = free(np.asarray(x, dtype=float))
    for xj, force in zip(xs, forces):
        w = w + force * _stepped_green(x, xj, reach_l, tension)
    points = [(float(xj), float(f)) for xj, f in zip(xs, forces)] + [(xp, -p) for xp, p in loads]

    def slope(at: np.ndarray, right: bool) -> np.ndarray:
        """H y' / H from either side: the flux H y' jumps by -F at an upward force F."""
        at = np.asarray(at, dtype=float)
        flux = height / reach_l + q * (at - moment_l / reach_l)
        for xj, force in points:
            r_j = float(tension.reach(np.array([xj]))[0])
            after = at > xj if not right else at >= xj
            flux = flux + force * np.where(after, -r_j, reach_l - r_j) / reach_l
        return flux / tension.at(at, right)

    return w, forces, slope


def roller_steps(
    points: np.ndarray, forces: np.ndarray, slopes: np.ndarray, tension: float, right_anchor: str = "counterweight"
) -> SteppedTension:
    """The horizontal tension stepped at every point force: H_right - H_left = F t (N; F up on the rope,
    t the rope's mean slope there, the force normal to the rope), H = S (``tension``) in the last piece at a
    counterweight, the mean of the first and last pieces S at a fixed anchor."""
    order = np.argsort(points)
    steps = np.asarray(forces, dtype=float)[order] * np.asarray(slopes, dtype=float)[order]
    values = np.concatenate([[0.0], np.cumsum(steps)])
    shift = tension - values[-1] if right_anchor == "counterweight" else tension - 0.5 * values[-1]
    return SteppedTension(np.asarray(points, dtype=float)[order], values + shift)


def string_frequencies(
    n: np.ndarray | int, span: float, tension: float, mass_per_length: float, bending_stiffness: float = 0.0
) -> np.ndarray:
    """Natural frequencies of a pinned string (optionally with EI), Hz.

    f_n = k_n sqrt((S + EI k_n^2) / mu) / (2 pi), k_n = n pi / L; for EI = 0
    this is n c / (2 L).
    """
    k = np.asarray(n, dtype=float) * math.pi / span
    return k * np.sqrt((tension + bending_stiffness * k**2) / mass_per_length) / (2.0 * math.pi)


def moving_force_modal(
    x: np.ndarray,
    t: np.ndarray,
    span: float,
    tension: float,
    mass_per_length: float,
    force: float,
    speed: float,
    modes: int = 2000,
) -> np.ndarray:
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


def moving_force_under_load(
    t: np.ndarray, tension: float, mass_per_length: float, force: float, speed: float
) -> np.ndarray:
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


def rocker_moment(
    sheave_forces: np.ndarray | Sequence[float],
    sheave_points: np.ndarray,
    pivot: Sequence[float],
    angle: float,
    axle_height: float,
    total_mass: float,
    gravity: float,
) -> float:
    """Moment about the pivot on the rocker, N m, counter-clockwise positive.

    The rope pushes each sheave down with its contact force F_i at the contact
    point x_i; the rocker's whole weight acts at its centre of mass, (0, d) in
    the rocker frame rotated by ``angle``. Zero at a static equilibrium.
    """
    levers = np.asarray(sheave_points, dtype=float).reshape(-1, 2)[:, 0] - pivot[0]
    rope_moment = -float(np.dot(levers, np.asarray(sheave_forces, dtype=float)))
    weight_moment = total_mass * gravity * axle_height * math.sin(angle)
    return rope_moment + weight_moment


# -- a roller battery on the string -----------------------------------------------------
#
# The beams of a balanced battery (ropeway_spec.battery: heap order, absolute
# angles, ends (+-a, d) and centre of mass (0, d) in a beam's frame, roller tops
# (+-a, d + R) on the leaves) each in moment balance about their own pivot, on
# the exact string polygon: every external force on the battery is vertical, so
# a child beam loads its parent's end with its whole subtree's downward load.


def _battery_frames(pivot: Sequence[float], levels: Sequence[tuple[float, float, float]], angles: np.ndarray):
    """Pivot and (cos, sin) of every beam, heap order; ``levels``: (a, d, mass) per level."""
    count = len(angles)
    pivots, turns = np.zeros((count, 2)), np.column_stack([np.cos(angles), np.sin(angles)])
    pivots[0] = pivot
    for j in range(1, count):
        parent = (j - 1) // 2
        a, d, _ = levels[(parent + 1).bit_length() - 1]
        c, s = turns[parent]
        side = -a if j % 2 == 1 else a
        pivots[j] = pivots[parent] + (c * side - s * d, s * side + c * d)
    return pivots, turns


def battery_tops(
    pivot: Sequence[float], levels: Sequence[tuple[float, float, float]], radius: float, angles: np.ndarray
) -> np.ndarray:
    """Roller tops [x, y], m, left to right, at the beam ``angles`` (rad, heap order)."""
    pivots, turns = _battery_frames(pivot, levels, angles)
    a, d, _ = levels[-1]
    first = 2 ** (len(levels) - 1) - 1
    out = []
    for j in range(first, len(angles)):
        c, s = turns[j]
        out += [pivots[j] + (c * x - s * (d + radius), s * x + c * (d + radius)) for x in (-a, a)]
    return np.array(out)


def battery_moments(
    forces: np.ndarray,
    pivot: Sequence[float],
    levels: Sequence[tuple[float, float, float]],
    radius: float,
    roller_mass: float,
    angles: np.ndarray,
    gravity: float,
    slopes: np.ndarray | None = None,
) -> np.ndarray:
    """Moment about its own pivot on every beam, N m, CCW +, heap order: zero at a static equilibrium.

    A leaf beam carries its rollers' weights at its ends and the rope's push F_k
    down at the roller tops; a beam above carries at each end the child's subtree
    load (its rollers' forces and every weight below); each beam's weight acts at
    its centre of mass. With the rope's slopes t_k at the rollers the push is
    normal to the rope, F_k (t_k, -1), and its horizontal part F_k t_k passes up
    the tree as well (None: vertical, F_k (0, -1)).
    """
    pivots, turns = _battery_frames(pivot, levels, angles)
    count, first = len(angles), 2 ** (len(levels) - 1) - 1
    tops = battery_tops(pivot, levels, radius, angles)
    pull = np.zeros(len(forces)) if slopes is None else np.asarray(forces) * np.asarray(slopes)
    load = np.zeros(count)  # downward load of each beam's subtree on its pivot, N
    side = np.zeros(count)  # its horizontal load on the pivot, N
    moments = np.zeros(count)
    for j in range(count - 1, -1, -1):
        a, d, mass = levels[(j + 1).bit_length() - 1]
        c, s = turns[j]
        moments[j] = -(-s * d) * mass * gravity  # the centre of mass at x = -d sin(theta) from the pivot
        load[j] = mass * gravity
        if j >= first:
            for k, x in ((2 * (j - first), -a), (2 * (j - first) + 1, a)):
                moments[j] -= (c * x - s * d) * roller_mass * gravity + (tops[k, 0] - pivots[j, 0]) * forces[k]
                moments[j] -= (tops[k, 1] - pivots[j, 1]) * pull[k]
                load[j] += roller_mass * gravity + forces[k]
                side[j] += pull[k]
        else:
            for child in (2 * j + 1, 2 * j + 2):
                moments[j] -= (pivots[child, 0] - pivots[j, 0]) * load[child]
                moments[j] -= (pivots[child, 1] - pivots[j, 1]) * side[child]
                load[j] += load[child]
                side[j] += side[child]
    return moments


def battery_statics(
    span: float,
    tension: float,
    mass_per_length: float,
    gravity: float,
    pivot: Sequence[float],
    levels: Sequence[tuple[float, float, float]],
    radius: float,
    roller_mass: float,
    stiffness: float,
    loads: Sequence[tuple[float, float]] = (),
    normal: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A battery's static beam angles (rad), roller forces (N) and tops (m) on the exact string
    (``normal``: the rope's push normal to itself, see :func:`tower_contacts`).

    For trial angles the string (:func:`string_static`) rests on the roller tops
    as springs of the contact ``stiffness``; the angles are the root of every
    beam's moment (:func:`battery_moments`, Powell's hybrid method from level
    beams). Every roller must press (F > 0), else ValueError. The one-tower case
    of :func:`tower_contacts`.
    """
    tower = BatteryTower(tuple(pivot), tuple(levels), radius, roller_mass, stiffness)
    s = tower_contacts(span, tension, mass_per_length, gravity, [tower], loads, normal=normal)
    return s.angles, s.forces, s.points


# -- several towers on one string --------------------------------------------------------
#
# Fixed sheaves are springs at their contact points; each battery (a rocker is a
# one-level battery: its body the beam, its sheaves the rollers) has its beams in
# moment balance about their own pivots. The string polygon couples them: one
# Green's-function solve over every tower's contacts for trial angles, and the
# angles of every battery together are the root of every beam's moment.


@dataclass(frozen=True)
class FixedTower:
    """Sheaves held at their contact points: ``springs`` (x_i, y_i, k_i), m, m, N/m (as :func:`string_static`)."""

    springs: tuple[tuple[float, float, float], ...]
    side: float = 1.0
    """+1: the rope rests on them (F > 0); -1: hold-down rollers (F < 0)."""


@dataclass(frozen=True)
class BatteryTower:
    """A balanced battery (or a rocker: one level) as :func:`battery_moments` takes it."""

    pivot: tuple[float, ...]
    """Pivot of the top beam [x, y], m."""
    levels: tuple[tuple[float, float, float], ...]
    """(a, d, beam mass) per level, top first, m, m, kg."""
    radius: float
    """Roller radius R, m: the contact points (+-a, d + side R) of the leaf beams."""
    roller_mass: float
    """Mass of each roller, kg."""
    stiffness: float
    """Contact stiffness, N/m."""
    side: float = 1.0
    """+1: the rope rests on the rollers; -1: hold-down rollers (contact at their bottoms, F < 0)."""

    @property
    def beams(self) -> int:
        """Number of beams, 2^levels - 1."""
        return 2 ** len(self.levels) - 1


@dataclass(frozen=True)
class Stepping:
    """How the horizontal tension steps (:func:`roller_steps`): at a ``right_anchor`` "counterweight" H = S
    in the last span, "fixed": the mean of both end spans' H is S; ``loads``: the point loads too push normal to
    the rope (a cabin on a frictionless sliding grip) and step H, else they hang vertically."""

    right_anchor: str = "counterweight"
    loads: bool = False


#: The fixed point of the stepped tension ends when no piece changes by more than this part of S.
STEP_RTOL = 1e-13


def _stepped_polygon(
    span: float,
    height: float,
    tension: float,
    mu: float,
    gravity: float,
    springs: Sequence[tuple[float, float, float]],
    loads: Sequence[tuple[float, float]],
    stepping: Stepping,
) -> tuple[np.ndarray, np.ndarray, SteppedTension]:
    """The polygon on ``springs`` with the tension stepped by its own forces: the fixed point of
    :func:`roller_steps` from H = S (each pass shrinks the change by about the steps' share of S).
    Returns (forces, mean slopes at the springs, the tension)."""
    xs = np.array([sp[0] for sp in springs], dtype=float)
    xp = np.array([x for x, _ in loads], dtype=float) if stepping.loads else np.zeros(0)
    up = np.array([-p for _, p in loads], dtype=float) if stepping.loads else np.zeros(0)
    steps = constant_tension(tension)
    for _ in range(200):
        _, forces, slope = stepped_string_static(xs, span, height, steps, mu, gravity, springs, loads)
        at = np.concatenate([xs, xp])
        mean = 0.5 * (slope(at, False) + slope(at, True))
        new = roller_steps(at, np.concatenate([forces, up]), mean, tension, stepping.right_anchor)
        same = len(new.values) == len(steps.values)
        change = float(np.max(np.abs(new.values - steps.values))) if same else np.inf
        steps = new
        if change <= STEP_RTOL * tension:
            return forces, mean[: len(xs)], steps
    raise ValueError("stepped string: the horizontal tension did not settle")


@dataclass(frozen=True)
class TowerStatics:
    """The exact statics of several towers on the string (:func:`tower_contacts`)."""

    angles: np.ndarray
    """Beam angles, rad (tower by tower, heap order)."""
    forces: np.ndarray
    """Sheave forces up on the rope, N (the vertical component of a normal push)."""
    points: np.ndarray
    """Contact points (x, y), m."""
    tension: SteppedTension
    """The horizontal tension, N."""
    slopes: np.ndarray
    """The polygon's mean slope dy/dx at each contact (the mean of its two sides), 1."""


def tower_contacts(
    span: float,
    tension: float,
    mass_per_length: float,
    gravity: float,
    towers: Sequence[FixedTower | BatteryTower],
    loads: Sequence[tuple[float, float]] = (),
    height: float = 0.0,
    normal: bool = False,
    stepped: Stepping | None = None,
) -> TowerStatics:
    """The exact statics of several towers on the string, in tower order: beam angles (rad; tower by tower,
    heap order), sheave forces (N, up on the rope), contact points (m), the horizontal tension of the solution
    and the polygon's slopes at the contacts (:class:`TowerStatics`).

    ``normal``: the rope pushes each roller normal to itself (its slope there the mean of the
    polygon's two sides), else vertically (:func:`battery_moments`).
    ``stepped``: the horizontal tension steps at every sheave (:class:`Stepping`), else S throughout.

    The string polygon (:func:`inclined_string_static`, the chord from (0, 0) to
    (L, ``height``)) rests on every tower's contact points as springs; every
    battery's beams in moment balance (:func:`battery_moments`), all angles one
    root (Powell's hybrid method from level beams). Every sheave must press on
    its side, else ValueError.
    """
    beams = [t.beams if isinstance(t, BatteryTower) else 0 for t in towers]
    ends = np.cumsum([0, *beams])

    def solve(
        angles: np.ndarray, slopes_too: bool
    ) -> tuple[np.ndarray, np.ndarray, list[int], np.ndarray | None, SteppedTension]:
        tops, springs, counts = [], [], []
        for t, a, b in zip(towers, ends[:-1], ends[1:]):
            if isinstance(t, BatteryTower):
                points = battery_tops(t.pivot, t.levels, t.side * t.radius, angles[a:b])
                tops += list(points)
                springs += [(x, y, t.stiffness) for x, y in points]
                counts.append(len(points))
            else:
                tops += [(x, y) for x, y, _ in t.springs]
                springs += list(t.springs)
                counts.append(len(t.springs))
        points = np.array(tops, dtype=float).reshape(-1, 2)
        if stepped is not None:
            forces, mean, steps = _stepped_polygon(
                span, height, tension, mass_per_length, gravity, springs, loads, stepped
            )
            return points, forces, counts, mean if slopes_too else None, steps
        string = (span, height, tension, mass_per_length, gravity, springs, loads)
        _, forces = inclined_string_static(points[:, 0], *string)
        slopes = None
        if slopes_too:  # the polygon's mean slope at each contact
            step = 1e-6 * span
            left = inclined_string_static(points[:, 0] - step, *string)[0]
            slopes = (inclined_string_static(points[:, 0] + step, *string)[0] - left) / (2 * step)
        return points, forces, counts, slopes, constant_tension(tension)

    def moments(angles: np.ndarray) -> np.ndarray:
        _, forces, counts, slopes, _ = solve(angles, normal)
        first = np.cumsum([0, *counts])
        out = [
            battery_moments(
                forces[c0:c1],
                t.pivot,
                t.levels,
                t.side * t.radius,
                t.roller_mass,
                angles[a:b],
                gravity,
                None if slopes is None else slopes[c0:c1],
            )
            for t, a, b, c0, c1 in zip(towers, ends[:-1], ends[1:], first[:-1], first[1:])
            if isinstance(t, BatteryTower)
        ]
        return np.concatenate(out)

    angles = np.zeros(int(ends[-1]))
    if len(angles):
        angles = root(moments, angles, method="hybr", options={"xtol": 1e-14}).x
    tops, forces, counts, slopes, steps = solve(angles, True)
    sides = np.concatenate([np.full(n, t.side) for t, n in zip(towers, counts)])
    if not np.all(sides * forces > 0):
        raise ValueError(f"a roller is off the string (forces {forces}): the spring solution is not the contact one")
    assert slopes is not None
    return TowerStatics(angles, forces, tops, steps, slopes)


# -- a point mass crossing a taut string -------------------------------------------------
#
# A mass m enters the string at x = 0 at t = 0 and moves at constant speed v
# (below c = sqrt(S / mu)), held to the string point under it, from the
# string's static sag w_s(x) = mu g x (x - L) / (2 S). Its force on the
# string (down +) is F = m d^2/dt^2 w(v t, t) + m g. With w = w_s + u, u
# solves mu u_tt - S u_xx = -F(t) delta(x - v t) from rest, and along the
# path w_s(v t)'' = v^2 mu g / S: the sag adds the effective gravity
# g_eff = g (1 + v^2 / c^2). The string's Green's function in time (an impulse
# at (xi, tau) lifts c / (2 S) over |x - xi| < c (t - tau), mirrored at the
# anchor x = 0) gives the integral equation
#
#     u(v t, t) = -(c / 2S) int_0^t F(tau) [1 - H(c (t - tau) - v (t + tau))] dtau
#               = -(c / 2S) (I(t) - I(alpha t)),  I' = F,  alpha = (c - v) / (c + v),
#
# valid until the front reflected at x = L meets the mass, t_r = 2 L / (c + v).
# With F = m (g_eff + u'') it becomes a functional (pantograph) differential
# equation in the force alone,
#
#     tau_m (F'(t) - alpha^2 F'(alpha t)) = m g_eff - F(t),  tau_m = m c / (2 S),
#
# with F(0) = 0: the mass enters with the vertical speed of the rope point
# under it, v w_s'(0), and a finite force then makes u'(0+) = 0. Its
# massless-string limit (c -> inf) is m v (t F)'' / S + F = m g, solved by
# Bessel's function: F = m g (1 - 2 J1(z) / z), z = 2 sqrt(S t / (m v)).

#: The power series of the pantograph equation up to t = tau_m (its terms then
#: shrink monotonically, no cancellation); beyond, the method of steps.
_SERIES_REACH = 1.0
_SERIES_TERMS = 60
#: Chebyshev nodes of F' on each piece of the method of steps (F is entire: 1e-13 at 24).
_CHEBYSHEV = 24


def _moving_mass_constants(tension, mass_per_length, mass, speed, gravity) -> tuple[float, float, float, float]:
    """(alpha, tau_m [s], m g_eff [N], c [m/s]) of the pantograph equation."""
    c = math.sqrt(tension / mass_per_length)
    if not 0.0 < speed < c:
        raise ValueError(f"moving mass: the speed {speed} m/s must lie in (0, c = {c:.6g} m/s)")
    return (c - speed) / (c + speed), mass * c / (2.0 * tension), mass * gravity * (1.0 + (speed / c) ** 2), c


def _pantograph_series(alpha: float, tau: float, load: float) -> np.ndarray:
    """Taylor coefficients a_k of F(t) = sum_k a_k t^k with F(0) = 0."""
    a = np.zeros(_SERIES_TERMS)
    for k in range(1, _SERIES_TERMS):  # k a_k (1 - alpha^(k+1)) tau = [k = 1] m g_eff - a_(k-1)
        a[k] = ((load if k == 1 else 0.0) - a[k - 1]) / (tau * k * (1.0 - alpha ** (k + 1)))
    return a


def moving_mass_force(
    t: np.ndarray, tension: float, mass_per_length: float, mass: float, speed: float, gravity: float
) -> tuple[np.ndarray, np.ndarray]:
    """(F, I): the force of a mass entering a string at its anchor (N, down +) and its time integral (N s).

    The solution of the pantograph equation above (F(0) = 0) at times t >= 0,
    s: a power series up to t0 = tau_m, then the method of steps on the
    pieces [t0 / alpha^j, t0 / alpha^(j + 1)], where F'(alpha t) lies in a
    piece already solved (DOP853, rtol 1e-11; F' of each solved piece kept
    as a Chebyshev interpolant of the equation itself). A string without a
    far end: the caller limits t to the first reflection
    (:func:`moving_mass_under_load`).
    """
    alpha, tau, load, _ = _moving_mass_constants(tension, mass_per_length, mass, speed, gravity)
    a = _pantograph_series(alpha, tau, load)
    k = np.arange(_SERIES_TERMS)
    t0 = _SERIES_REACH * tau
    t = np.asarray(t, dtype=float)

    def series(s: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        powers = np.asarray(s, dtype=float)[..., None] ** k
        return powers @ a, powers[..., :-1] @ (a[1:] * k[1:]), (powers * np.asarray(s)[..., None]) @ (a / (k + 1))

    pieces: list[
        tuple[float, float, Callable[[Any], np.ndarray], Callable[[Any], np.ndarray]]
    ] = []  # (start, end, [F, I](s), F'(s))

    def rate(s: float) -> float:
        """F'(s) below the piece being solved."""
        if s <= t0:
            return float(series(s)[1])
        lo, hi, _, slope = next(p for p in reversed(pieces) if p[0] <= s)
        return float(slope(min(s, hi)))

    y, lo = np.array([float(v) for v in series(t0)[::2]]), t0
    while lo < float(np.max(t, initial=0.0)):
        hi = lo / alpha
        sol = solve_ivp(
            lambda s, y: [(load - y[0]) / tau + alpha**2 * rate(alpha * s), y[0]],
            (lo, hi),
            y,
            method="DOP853",
            rtol=1e-11,
            atol=1e-11 * load,
            dense_output=True,
        )
        nodes = lo + (hi - lo) * (1 - np.cos(np.pi * (np.arange(_CHEBYSHEV) + 0.5) / _CHEBYSHEV)) / 2
        values = [(load - sol.sol(s)[0]) / tau + alpha**2 * rate(alpha * s) for s in nodes]
        pieces.append((lo, hi, sol.sol, BarycentricInterpolator(nodes, values)))
        y, lo = sol.y[:, -1], hi
    F, _, I = series(np.minimum(t, t0))
    for lo, hi, dense, _ in pieces:
        inside = (t > lo) & (t <= hi * (1 + 1e-12))
        if inside.any():
            F[inside], I[inside] = dense(np.minimum(t[inside], hi))
    return F, I


def moving_mass_under_load(
    t: np.ndarray, span: float, tension: float, mass_per_length: float, mass: float, speed: float, gravity: float
) -> tuple[np.ndarray, np.ndarray]:
    """(w, F) under a mass entering a sagging string at x = 0: deflection (m, up +) and force (N, down +).

    w(v t, t) = w_s(v t) - (c / 2S) (I(t) - I(alpha t)); valid for t up to
    :func:`first_reflection_time` (a ValueError beyond).
    """
    alpha, _, _, c = _moving_mass_constants(tension, mass_per_length, mass, speed, gravity)
    t = np.asarray(t, dtype=float)
    if np.any(t > first_reflection_time(span, tension, mass_per_length, speed) * (1 + 1e-12)):
        raise ValueError("moving mass: t beyond the first reflection from the far anchor")
    F, I = moving_mass_force(
        np.concatenate([t.ravel(), alpha * t.ravel()]), tension, mass_per_length, mass, speed, gravity
    )
    F, I, I_back = F[: t.size].reshape(t.shape), I[: t.size].reshape(t.shape), I[t.size :].reshape(t.shape)
    return self_weight(speed * t, span, tension, mass_per_length, gravity) - c / (2 * tension) * (I - I_back), F


def moving_mass_massless(
    t: np.ndarray, tension: float, mass: float, speed: float, gravity: float
) -> tuple[np.ndarray, np.ndarray]:
    """(w, F) of the massless-string limit near the anchor (v t << L): w = -v t F / S, F = m g (1 - 2 J1(z) / z).

    z = 2 sqrt(S t / (m v)); F(0) = 0, as in the pantograph equation.
    """
    t = np.asarray(t, dtype=float)
    z = 2.0 * np.sqrt(tension * t / (mass * speed))
    small = z < 1e-4
    zs = np.where(small, 1.0, z)
    ratio = np.where(small, 1.0 - z**2 / 8.0, 2.0 * j1(zs) / zs)
    F = mass * gravity * (1.0 - ratio)
    return -speed * t * F / tension, F


# -- the rocker's small swing on the string ------------------------------------------------
#
# About a static equilibrium (contact points x_j, vertical contact forces F_j on the
# rope, angle phi_0) the rocker turns by theta; its contact points (frame (fx, fy)
# rotated by phi_0 about the pivot: X_j, Y_j relative to the pivot) move by
# (-Y_j, X_j) theta. The penetration of contact j changes by l_j theta - w_j with the
# kinematic lever l_j = X_j + s_j Y_j (s_j the string's mean slope there: the contact
# slides along the rope), so the rope feels f_j = k_c (l_j theta - w_j) up. The string
# answers harmonic forces through its dynamic Green's function
#     G(x, xi; omega) = sin(k x<) sin(k (L - x>)) / (S k sin(k L)),  k = omega / c,
# and the rocker through J theta'' = -sum X_j f_j + K_g theta, with the geometric
# stiffness K_g = sum F_j Y_j + m_tot g d cos(phi_0) (the loads act above the pivot).
# The frequencies are the roots of the determinant of that linear system in (w, theta),
# with its rope rows multiplied by S k sin(k L) so that it has no poles. The residue of G
# at a mode of the whole span is of rank one, so that product has a zero of order n - 1
# at every such mode (n contacts): it is divided out, otherwise they would pass for roots.


def rocker_swing_matrix(
    omega: float,
    span: float,
    tension: float,
    mass_per_length: float,
    contact_x: Sequence[float],
    levers: Sequence[float],
    moment_arms: Sequence[float],
    contact_stiffness: float,
    inertia: float,
    geometric_stiffness: float,
) -> np.ndarray:
    """The (n + 1, n + 1) matrix of the linearised string-rocker system at omega (rad/s), rows scaled to O(1)."""
    k = omega * math.sqrt(mass_per_length / tension)
    x = np.asarray(contact_x, dtype=float)
    lo, hi = np.minimum.outer(x, x), np.maximum.outer(x, x)
    green = np.sin(k * lo) * np.sin(k * (span - hi)) * contact_stiffness  # G S k sin(kL) times k_c
    lever, arm = np.asarray(levers, dtype=float), np.asarray(moment_arms, dtype=float)
    n = len(x)
    m = np.zeros((n + 1, n + 1))
    m[:n, :n] = tension * k * math.sin(k * span) * np.eye(n) + green
    m[:n, n] = -green @ lever
    m[n, :n] = -contact_stiffness * arm
    m[n, n] = contact_stiffness * float(arm @ lever) - geometric_stiffness - inertia * omega**2
    scale = np.array([tension * k + contact_stiffness] * n + [contact_stiffness * float(arm @ arm)])
    return m / scale[:, None]


def rocker_swing_frequencies(f_max: float, points: int = 20000, **system: Any) -> np.ndarray:
    """Natural frequencies (Hz, ascending, up to f_max) of the undamped string with the rocker.

    ``system`` holds the arguments of :func:`rocker_swing_matrix` after omega.
    The determinant is scanned on ``points`` frequencies and each sign change
    refined by Brent's method; a sign change across a pole (at a whole-span mode when
    the divided determinant has no root there) is left out.
    """
    from scipy.optimize import brentq

    n = len(system["contact_x"])
    span, speed = system["span"], math.sqrt(system["tension"] / system["mass_per_length"])

    def det(f: float) -> float:
        spurious = math.sin(2 * math.pi * f * span / speed) ** (n - 1)
        return float(np.linalg.det(rocker_swing_matrix(2 * math.pi * f, **system))) / spurious

    grid = np.linspace(f_max / points, f_max, points)
    values = np.array([det(f) for f in grid])
    roots = [brentq(det, a, b, xtol=1e-12) for a, b, va, vb in zip(grid, grid[1:], values, values[1:]) if va * vb < 0]
    return np.array([f for f in roots if abs(det(f)) < 1e-6 * max(1.0, float(np.median(np.abs(values))))])


# -- damped point supports -------------------------------------------------------------------
#
# Fixed sheaves in permanent contact through spring-dashpots (k_c, c_c): the rope feels
# f_j = -(k_c + i omega c_c) w_j at x_j, so w = G f has a solution where
# det(S k sin(k L) I + G~ K) / sin(k L)^(n - 1) = 0 (G~ = S k sin(k L) G, as for the rocker).
# The roots are complex, omega = omega_d + i sigma for motions e^(i omega t): sigma is the
# decay rate the dashpots give.


def damped_supports_root(
    guess: complex,
    span: float,
    tension: float,
    mass_per_length: float,
    contact_x: Sequence[float],
    contact_stiffness: float,
    contact_damping: float,
) -> complex:
    """The complex natural frequency omega (rad/s; its imaginary part the decay rate, 1/s) of the string on
    spring-dashpot point supports, refined by the secant method from ``guess`` (e.g. 2 pi f + i sigma fitted)."""
    from scipy.optimize import newton

    x = np.asarray(contact_x, dtype=float)
    lo, hi = np.minimum.outer(x, x), np.maximum.outer(x, x)
    speed = math.sqrt(tension / mass_per_length)

    def det(omega: complex) -> complex:
        k = omega / speed
        support = contact_stiffness + 1j * omega * contact_damping
        sin_span = np.sin(k * span)
        matrix = tension * k * sin_span * np.eye(len(x)) + np.sin(k * lo) * np.sin(k * (span - hi)) * support
        return complex(np.linalg.det(matrix / (tension * k + support))) / sin_span ** (len(x) - 1)

    return complex(newton(det, complex(guess), tol=1e-12, maxiter=200))
