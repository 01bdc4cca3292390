"""The roller battery's geometry in the multibody model (no Exudyn): beam pivots, rollers.

Beams in heap order (ropeway_spec.battery): beam j's children are 2j + 1 (on
its left end) and 2j + 2 (right end); each beam's frame has its origin at its
pivot, its ends at (+-a, d) and its centre of mass at (0, d); the rollers'
axles are the leaf beams' ends, their contact points the tops (+-a, d + R).
"""

from __future__ import annotations

import math

import numpy as np

from ropeway_spec.battery import beam_count, beam_level
from ropeway_spec.scenario import Support


def beam_geometry(support: Support) -> tuple[np.ndarray, np.ndarray]:
    """(a, d) of every beam, m, in beam order."""
    levels = support.level
    chosen = [levels[beam_level(b)] for b in range(beam_count(len(levels)))]
    return np.array([lv.half_spacing for lv in chosen], float), np.array([lv.axle_height for lv in chosen], float)


def _rotate(angle: float, x: float, y: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * x - s * y, s * x + c * y])


def pivots(support: Support, angles: np.ndarray) -> np.ndarray:
    """Pivot [x, y] of every beam at the beam angles ``angles`` (rad), m, shape (beams, 2)."""
    a, d = beam_geometry(support)
    assert support.pivot is not None, "a battery has a pivot"
    out = np.zeros((len(a), 2))
    out[0] = support.pivot
    for b in range(1, len(a)):
        parent = (b - 1) // 2
        side = -1.0 if b % 2 == 1 else 1.0
        out[b] = out[parent] + _rotate(angles[parent], side * a[parent], d[parent])
    return out


def leaves(support: Support) -> range:
    """The leaf beams (the ones carrying the rollers)."""
    n = len(support.level)
    return range(beam_count(n - 1), beam_count(n))


def roller_points(support: Support, angles: np.ndarray, height: float) -> np.ndarray:
    """Points (+-a, d + height) of every leaf beam, left to right, m, shape (rollers, 2)."""
    a, d = beam_geometry(support)
    at = pivots(support, angles)
    return np.array(
        [at[b] + _rotate(angles[b], side * a[b], d[b] + height) for b in leaves(support) for side in (-1, 1)]
    )


def centres(support: Support, angles: np.ndarray) -> np.ndarray:
    """Roller centres (axles) [x, y], m, shape (rollers, 2)."""
    return roller_points(support, angles, 0.0)


def tops(support: Support, angles: np.ndarray) -> np.ndarray:
    """Roller contact points (their tops in the leaf beam's frame; hold-down rollers' bottoms) [x, y], m."""
    return roller_points(support, angles, support.side_sign * support.sheave_radius)
