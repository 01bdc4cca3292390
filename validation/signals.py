"""Small signal measures used by summaries, metrics and tests alike."""

from __future__ import annotations

import numpy as np

from ropeway_spec.results import LIFTOFF_FORCE


def liftoff_intervals(t: np.ndarray, force: np.ndarray, threshold: float = LIFTOFF_FORCE) -> list[list[float]]:
    """Intervals [t_start, t_end] (s) where a sheave force is below ``threshold`` N.

    Boundaries are the output samples that bracket the unloaded stretch, so a
    single unloaded sample gives a zero-length interval at that time.
    """
    off = np.asarray(force) < threshold
    if not off.any():
        return []
    edges = np.diff(off.astype(int))
    starts: list[int | np.intp] = list(np.flatnonzero(edges == 1) + 1)
    ends: list[int | np.intp] = list(np.flatnonzero(edges == -1))
    if off[0]:
        starts.insert(0, 0)
    if off[-1]:
        ends.append(len(off) - 1)
    return [[float(t[a]), float(t[b])] for a, b in zip(starts, ends)]


def peak(t: np.ndarray, values: np.ndarray) -> dict[str, float]:
    """Largest and smallest value of a signal with their times."""
    values = np.asarray(values)
    i_max, i_min = int(np.argmax(values)), int(np.argmin(values))
    return {
        "max": float(values[i_max]),
        "t_max": float(t[i_max]),
        "min": float(values[i_min]),
        "t_min": float(t[i_min]),
    }


def liftoff_time(t: np.ndarray, force: np.ndarray, threshold: float = LIFTOFF_FORCE) -> float:
    """Total time a sheave is lifted off, s: each sample below ``threshold`` N counts one output step.

    The same samples as :func:`liftoff_intervals`; a single unloaded sample
    counts one step (its interval has zero length).
    """
    t = np.asarray(t, dtype=float)
    if len(t) < 2:
        return 0.0
    return float(np.count_nonzero(np.asarray(force) < threshold) * (t[1] - t[0]))


def local_maxima(values: np.ndarray) -> np.ndarray:
    """The interior samples larger than both neighbours (a plateau counts once, at its start)."""
    v = np.asarray(values, dtype=float)
    if len(v) < 3:
        return np.zeros(0)
    rise = np.diff(v)
    nonzero = np.flatnonzero(rise != 0)  # skip flat stretches: compare each sample with the next change
    if len(nonzero) < 2:
        return np.zeros(0)
    signs = np.sign(rise[nonzero])
    peaks = nonzero[1:][(signs[:-1] > 0) & (signs[1:] < 0)]
    return v[peaks]
