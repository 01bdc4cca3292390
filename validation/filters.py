"""The low-pass filter applied to contact forces before they are compared.

A zero-phase Butterworth filter (scipy.signal.butter + sosfiltfilt: forward and
backward, so peaks keep their times) at ``tolerances.FORCE_FILTER_HZ``.
Penalty contact rings at the contact frequency; the filtered force is the
load the tower structure actually sees and the quantity that converges.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy import signal

from validation import tolerances


def describe() -> str:
    """One sentence naming the filter, for reports and metrics.json."""
    return (
        f"zero-phase Butterworth low-pass, order {tolerances.FORCE_FILTER_ORDER}, "
        f"cut-off {tolerances.FORCE_FILTER_HZ:g} Hz, applied forward and backward (scipy.signal.sosfiltfilt)"
    )


def lowpass(
    t: np.ndarray,
    values: np.ndarray,
    cutoff_hz: float = tolerances.FORCE_FILTER_HZ,
    order: int = tolerances.FORCE_FILTER_ORDER,
) -> np.ndarray:
    """Zero-phase low-pass of ``values`` sampled uniformly on ``t`` (s), along axis 0.

    A cut-off at or above the Nyquist frequency returns the signal unchanged;
    signals too short for filtfilt's padding are padded as far as they allow.
    """
    t = np.asarray(t, dtype=float)
    values = np.asarray(values, dtype=float)
    if len(t) < 2:
        return values.copy()
    nyquist = 0.5 / float(np.median(np.diff(t)))
    if cutoff_hz >= nyquist:
        return values.copy()
    sos = _design(order, cutoff_hz / nyquist).copy()  # scipy wants a writable array
    padlen = min(3 * (2 * len(sos) + 1), len(t) - 1)
    return signal.sosfiltfilt(sos, values, axis=0, padlen=padlen)


@lru_cache(maxsize=64)
def _design(order: int, cutoff: float) -> np.ndarray:
    """Second-order sections of the Butterworth low-pass at ``cutoff`` (fraction of Nyquist), read-only.

    Designing it costs about as much as filtering a run's forces, and a study filters thousands of runs
    on the same grid: the design is kept per (order, cut-off).
    """
    sos = signal.butter(order, cutoff, output="sos")
    sos.setflags(write=False)
    return sos
