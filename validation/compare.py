"""Two results on one grid: the common time grid and one x grid.

Dynamic results are on the contract's output grid t_k = k * output_step and
the map grid; comparing them asserts that the grids match rather than
resampling silently (a mismatch is a contract violation, not a difference).
Static deflection lines carry each model's own support and load points, so
both are interpolated (linearly, between points 0.1 m apart by default) onto
the union of the two grids after asserting they cover the same span.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ropeway_spec.results import DynamicResult, StaticResult
from validation.filters import lowpass

#: Two grids match when every point agrees to this, in the grid's unit
#: (s or m): far below any output step, far above rounding of k * step.
GRID_ATOL = 1.0e-9


class GridMismatch(ValueError):
    """Two results that should share a grid do not."""


def assert_same_grid(
    name: str, a: np.ndarray | Sequence[float], b: np.ndarray | Sequence[float], atol: float = GRID_ATOL
) -> None:
    """Raise GridMismatch unless ``a`` and ``b`` are the same grid."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise GridMismatch(f"{name}: {a.shape[0]} points against {b.shape[0]}")
    worst = float(np.max(np.abs(a - b))) if a.size else 0.0
    if worst > atol:
        raise GridMismatch(f"{name}: grids differ by up to {worst:.3g}")


@dataclass(frozen=True)
class StaticPair:
    """Two static deflection lines on one x grid."""

    x: np.ndarray
    w_a: np.ndarray
    w_b: np.ndarray


def common_static(a: StaticResult, b: StaticResult) -> StaticPair:
    """Both deflection lines on the union of their grids (same span asserted)."""
    assert_same_grid("static grid ends", [a.x[0], a.x[-1]], [b.x[0], b.x[-1]])
    x = np.union1d(a.x, b.x)
    return StaticPair(x, np.interp(x, a.x, a.w), np.interp(x, b.x, b.w))


@dataclass(frozen=True)
class Signal:
    """One compared signal of two runs on the common time grid."""

    name: str
    unit: str
    kind: str
    """"deflection", "angle", "force" or "filtered force" (selects the tolerance)."""
    a: np.ndarray
    b: np.ndarray


@dataclass(frozen=True)
class DynamicPair:
    """Two dynamic runs on one time grid and one map grid."""

    t: np.ndarray
    cabin_x: np.ndarray
    """The cabin's position, m; several cabins: the foremost (the largest x, L once any has left), which ends
    the checked window when the first of them nears the right anchor."""
    signals: list[Signal]
    map_x: np.ndarray
    map_a: np.ndarray
    map_b: np.ndarray
    cabin_paths: np.ndarray | None = None
    """Every cabin's position, m, shape (nt, cabins) (the first run's; None: ``cabin_x`` alone)."""

    def signal(self, name: str) -> Signal:
        """The signal called ``name``."""
        return next(s for s in self.signals if s.name == name)

    @property
    def under_cabin(self) -> Signal:
        """The deflection under the (first) cabin."""
        return next(s for s in self.signals if s.name.startswith("w under cabin"))


def signal_table(r: DynamicResult, with_rocker: bool) -> list[tuple[str, str, str, np.ndarray]]:
    """(name, unit, kind, values) of every compared signal of one run."""
    count = r.cabin_count
    rows = [
        ("w under cabin" + ("" if count == 1 else f" {k + 1}"), "m", "deflection", r.cabin_track(k)["rope_w_at_cabin"])
        for k in range(count)
    ]
    rows += [(f"w at {x:g} m", "m", "deflection", r.probe_w[:, i]) for i, x in enumerate(r.probe_x)]
    if with_rocker:
        rows.append(("rocker angle", "rad", "angle", r.rocker_angle))
    for i in range(r.sheave_forces.shape[1]):
        rows.append((f"sheave {i + 1} force", "N", "force", r.sheave_forces[:, i]))
        rows.append((f"sheave {i + 1} force, filtered", "N", "filtered force", lowpass(r.t, r.sheave_forces[:, i])))
    rows += [(name, unit, kind, np.asarray(r.extra[key])) for key, name, unit, kind in VEHICLE if key in r.extra]
    return rows


#: The carriage's compared signals (ropeway_spec.results.CARRIAGE_SIGNALS): key, name, unit, tolerance kind.
VEHICLE = (
    ("cabin_swing_angle", "cabin swing angle", "rad", "angle"),
    ("cabin_bearing_deflection", "bearing deflection", "m", "deflection"),
)


def common_dynamic(a: DynamicResult, b: DynamicResult, with_rocker: bool) -> DynamicPair:
    """Both runs' signals on the common time grid (asserted equal, not resampled)."""
    assert_same_grid("output times", a.t, b.t)
    assert_same_grid("map grid", a.map_x, b.map_x)
    assert_same_grid("probe positions", a.probe_x, b.probe_x)
    if a.sheave_forces.shape[1] != b.sheave_forces.shape[1]:
        raise GridMismatch(f"sheave count: {a.sheave_forces.shape[1]} against {b.sheave_forces.shape[1]}")
    rows_a, rows_b = signal_table(a, with_rocker), signal_table(b, with_rocker)
    if [r[0] for r in rows_a] != [r[0] for r in rows_b]:
        raise GridMismatch(f"signals: {[r[0] for r in rows_a]} against {[r[0] for r in rows_b]}")
    signals = [Signal(name, unit, kind, va, vb) for (name, unit, kind, va), (_, _, _, vb) in zip(rows_a, rows_b)]
    paths = np.column_stack([a.cabin_track(k)["cabin_x"] for k in range(a.cabin_count)])
    lead = a.cabin_x if a.cabin_count == 1 else paths.max(axis=1)
    return DynamicPair(a.t, lead, signals, a.map_x, a.map_w, b.map_w, paths)
