"""The result format shared by both formulations (the written contract).

Every model family exposes the same two entry points::

    solve_static(scenario: Scenario) -> StaticResult
    simulate(scenario: Scenario, progress: Callable[[float], None] | None = None) -> DynamicResult

1. ``solve_static`` returns the static equilibrium with the cabin at
   ``cabin.position`` (no cabin for ``load = "none"``), on the x grid of
   :func:`static_grid` plus the model's own support and load points.
2. ``simulate`` starts from that equilibrium and returns every signal on the
   time grid of :func:`output_times` exactly (``t[k] = k * output_step``), the
   space-time map on :func:`map_grid`. ``progress`` is called with the
   simulated time now and then; it must not change the result.
3. Solver settings come from the scenario (``[galerkin]`` / ``[mbs]``);
   ``solver`` in a result holds those settings and the solver's statistics.
4. Failure raises :class:`ropeway_spec.errors.SolverError` (no convergence) or
   :class:`ropeway_spec.errors.ScenarioError` (the input cannot be held); a
   model never returns partial data.

Heights: w, cabin_y, rope_w_at_cabin and the sheave points are absolute heights
(y = 0 at the left anchor; on an inclined span they include the chord h x / L).

Signs: w and cabin_y up positive; sheave forces are the magnitude of the
sheave's force on the rope (up; down for hold-down rollers, support.side;
>= 0); ``cabin_force`` is the cabin's force on the rope, positive down; the
rocker angle is counter-clockwise positive. Units SI.

Beams (ropeway_spec.battery): ``beam_angles`` holds every turning beam's
absolute angle, level by level, left to right (the rocker: its one angle);
``rocker_angle`` is the top beam's. Sheaves (rollers) are numbered left to right.
Several cabins (``Scenario.cabins``): the scalar and 1-D cabin fields are cabin
1's; ``StaticResult.cabins_x``/``cabins_force`` and ``DynamicResult.cabins``
hold every cabin's (empty with one cabin), and timeseries.csv names the columns
``cabin<k>_x``, ``cabin<k>_y``, ``rope_w_at_cabin<k>``, ``cabin<k>_force``
(k from 1, in cabin order; one cabin keeps ``cabin_x`` ...).
Several towers (``Scenario.towers``): sheaves left to right over all towers,
beams tower by tower (level by level, left to right within one);
``rocker_angle`` is the first beam's, and timeseries.csv writes it only when the
whole scenario has exactly one beam.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ropeway_spec.scenario import Scenario

#: A sheave whose contact force is below this is lifted off, N. Penalty
#: contact gives exactly zero when the rope is clear; the small threshold
#: absorbs the multibody contact's numerical residue.
LIFTOFF_FORCE = 1.0


def output_times(scenario: Scenario) -> np.ndarray:
    """The output time grid t_k = k * output_step up to the duration, s."""
    sim = scenario.simulation
    count = int(np.floor(sim.duration / sim.output_step + 1e-9)) + 1
    return np.arange(count) * sim.output_step


def map_grid(scenario: Scenario) -> np.ndarray:
    """The x grid of the space-time deflection map, m."""
    return np.linspace(0.0, scenario.rope.span, scenario.output.map_points)


def static_grid(scenario: Scenario, extra_points: np.ndarray | Sequence[float] = ()) -> np.ndarray:
    """Uniform static grid plus given points (supports, load), sorted, unique, m."""
    base = np.linspace(0.0, scenario.rope.span, scenario.output.static_points)
    points = np.asarray(extra_points, dtype=float).ravel()
    points = points[(points >= 0.0) & (points <= scenario.rope.span)]
    return np.unique(np.concatenate([base, points]))


def probe_column(x: float) -> str:
    """Column name of a probe: ``w_at_50``, ``w_at_37.5``."""
    return f"w_at_{x:g}"


@dataclass(frozen=True, eq=False)
class StaticResult:
    """Static equilibrium of rope, supports and cabin."""

    model: str
    """Formulation that produced it ("galerkin" or "mbs")."""
    x: np.ndarray
    """Grid along the span, m."""
    w: np.ndarray
    """Rope height on ``x`` (absolute, the left anchor at 0; the deflection from y = 0), m, up positive."""
    rocker_angle: float
    """Rocker angle phi, rad (0 without a rocker)."""
    sheave_forces: np.ndarray
    """Force of each sheave on the rope, N, shape (sheaves,)."""
    sheave_points: np.ndarray
    """Contact point [x, y] of each sheave, m, shape (sheaves, 2)."""
    cabin_x: float
    """Cabin position, m (nan without a cabin)."""
    cabin_force: float
    """Static force of the cabin on the rope, N, down positive (0 without)."""
    wall_time_s: float
    """Wall time of the static solve, s."""
    solver: dict[str, Any] = field(default_factory=dict)
    """Solver settings, residual reached and statistics."""
    extra: dict[str, float] = field(default_factory=dict)
    """Model-specific scalars with units in the key, e.g. ``anchor_tension_left_N``."""
    beam_angles: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Angle of every beam, rad, level by level, left to right, shape (beams,) (a rocker: one)."""
    right_height: float = 0.0
    """Height h of the right anchor (rope.right_height), m: the chord runs from (0, 0) to (L, h)."""
    cabins_x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Several cabins: each cabin's position, m, in cabin order (empty with one cabin: ``cabin_x``)."""
    cabins_force: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """Several cabins: each cabin's static force on the rope, N, down positive (empty with one cabin)."""

    @property
    def max_sag(self) -> float:
        """Largest sag below the chord, max(h x / L - w), m, >= 0 (-min(w) on a level span)."""
        chord = self.right_height * self.x / self.x[-1]
        return max(0.0, -float(np.min(self.w - chord)))

    def to_dict(self) -> dict[str, Any]:
        """The static.json content: every field as plain JSON, ``max_sag`` after ``w``."""
        data: dict[str, Any] = {}
        for item in dataclasses.fields(self):
            if item.name in ("cabins_x", "cabins_force") and not len(getattr(self, item.name)):
                continue  # one cabin: static.json as ever
            data[item.name] = _jsonable(getattr(self, item.name))
            if item.name == "w":
                data["max_sag"] = self.max_sag
        data["sheave_points"] = np.asarray(self.sheave_points, dtype=float).reshape(-1, 2).tolist()
        return data


#: The carriage load's own signals (``cabin.load = "carriage"``), each a key of
#: ``DynamicResult.extra`` and a timeseries.csv column after the standard ones,
#: with its unit and sign. The swing angle is absolute (from the vertical), so
#: the cabin's centre of mass is ``hanger_length * sin(angle)`` behind the
#: hanger point horizontally. ``cabin_x``, ``cabin_y`` and ``rope_w_at_cabin``
#: are the trolley's (on the rope), ``cabin_force`` the trolley's force on the
#: rope (N, down positive).
CARRIAGE_SIGNALS: dict[str, str] = {
    "cabin_swing_angle": "rad, from the vertical, positive when the cabin trails the hanger point",
    "cabin_bearing_deflection": "m, along the rope normal from the spring's rest, positive away from the rope",
    "cabin_excursion": "m, the trolley's position minus the drive point's, along the rope",
    "cabin_acceleration_x": "m/s^2, horizontal acceleration of the cabin's centre of mass",
    "cabin_acceleration_y": "m/s^2, vertical acceleration of the cabin's centre of mass",
    "towing_force": "N, tension of the towing spring cs (drive point minus trolley), positive pulling ahead",
}


@dataclass(frozen=True, eq=False)
class DynamicResult:
    """A dynamic run from the static equilibrium, on the output time grid."""

    model: str
    """Formulation that produced it."""
    static: StaticResult
    """The equilibrium the run started from."""
    t: np.ndarray
    """Output times, s, shape (nt,)."""
    cabin_x: np.ndarray
    """Cabin position along the span, m (stays at L after leaving)."""
    cabin_y: np.ndarray
    """Cabin's vertical position, m: the rope point for force/mass, the sprung
    mass's coordinate (rope point minus spring elongation) for oscillator."""
    rope_w_at_cabin: np.ndarray
    """Rope deflection at the cabin's position, m."""
    rocker_angle: np.ndarray
    """Rocker angle, rad (zeros without a rocker)."""
    sheave_forces: np.ndarray
    """Force of each sheave on the rope, N, shape (nt, sheaves)."""
    cabin_force: np.ndarray
    """Force of the cabin on the rope, N, down positive (0 once it has left)."""
    probe_x: np.ndarray
    """Probe positions, m, shape (probes,)."""
    probe_w: np.ndarray
    """Deflection at each probe, m, shape (nt, probes)."""
    map_x: np.ndarray
    """x grid of the space-time map, m."""
    map_w: np.ndarray
    """Deflection on ``map_x`` over time, m, shape (nt, map points)."""
    wall_time_s: float
    """Wall time of static and dynamic solve together, s."""
    solver: dict[str, Any] = field(default_factory=dict)
    """Solver settings and statistics (steps, function evaluations, ...)."""
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    """Model-specific signals on ``t`` with units in the key."""
    beam_angles: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    """Angle of every beam, rad, shape (nt, beams), level by level, left to right (a rocker: one)."""
    cabins: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 4)))
    """Several cabins: every cabin's signals, shape (nt, cabins, 4), the last axis :data:`CABIN_FIELDS`
    (cabin 1's are also the 1-D fields); empty (nt, 0, 4) with one cabin."""

    @property
    def cabin_count(self) -> int:
        """Number of cabins the result carries signals of (1 for a single cabin or none)."""
        return max(1, self.cabins.shape[1] if self.cabins.ndim == 3 else 0)

    def cabin_track(self, index: int) -> dict[str, np.ndarray]:
        """Cabin ``index``'s (0-based) signals by field name (:data:`CABIN_FIELDS`)."""
        if self.cabin_count == 1:
            if index != 0:
                raise IndexError(f"cabin {index}: the result has one cabin")
            return {name: getattr(self, name) for name in CABIN_FIELDS}
        return {name: self.cabins[:, index, j] for j, name in enumerate(CABIN_FIELDS)}

    def columns(self, with_rocker: bool, with_cabin_force: bool | Sequence[bool] = False) -> dict[str, np.ndarray]:
        """The timeseries.csv columns in their documented order (cabin_force, N down +, for the
        loads whose force varies: "mass" and "oscillator"; per cabin with several). With more than
        one beam the ``rocker_angle`` column gives way to ``beam<j>_angle`` for every beam; with
        several cabins each cabin's columns are ``cabin<k>_x``, ``cabin<k>_y``, ``rope_w_at_cabin<k>``
        and ``cabin<k>_force``, cabin after cabin."""
        count = self.cabin_count
        forces = [with_cabin_force] * count if isinstance(with_cabin_force, bool) else list(with_cabin_force)
        cols = {"t": self.t}
        for k in range(count):
            track, tag = self.cabin_track(k), "" if count == 1 else str(k + 1)
            cols[f"cabin{tag}_x"] = track["cabin_x"]
            cols[f"cabin{tag}_y"] = track["cabin_y"]
            cols[f"rope_w_at_cabin{tag}"] = track["rope_w_at_cabin"]
            if forces[k]:
                cols[f"cabin{tag}_force"] = track["cabin_force"]
        beams = self.beam_angles.shape[1] if self.beam_angles.ndim == 2 else 0
        if with_rocker and beams <= 1:
            cols["rocker_angle"] = self.rocker_angle
        for j in range(beams if beams > 1 else 0):
            cols[f"beam{j + 1}_angle"] = self.beam_angles[:, j]
        for i in range(self.sheave_forces.shape[1]):
            cols[f"sheave{i + 1}_force"] = self.sheave_forces[:, i]
        for i, x in enumerate(self.probe_x):
            cols[probe_column(float(x))] = self.probe_w[:, i]
        for name in CARRIAGE_SIGNALS:
            if name in self.extra:
                cols[name] = np.asarray(self.extra[name])
        return cols


#: The per-cabin signals, in the order of ``DynamicResult.cabins``'s last axis.
CABIN_FIELDS = ("cabin_x", "cabin_y", "rope_w_at_cabin", "cabin_force")


def cabin_stack(tracks: Sequence[dict[str, np.ndarray]]) -> np.ndarray:
    """Every cabin's signals (dicts by :data:`CABIN_FIELDS`) as ``DynamicResult.cabins``, shape (nt, cabins, 4)."""
    return np.stack([np.column_stack([np.asarray(t[name], float) for name in CABIN_FIELDS]) for t in tracks], axis=1)


def _json_float(value: float) -> float | None:
    value = float(value)
    return value if np.isfinite(value) else None


def _jsonable(value: Any) -> Any:
    """Plain-JSON copy of nested dicts, lists, numpy scalars and arrays."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    if isinstance(value, float):
        return value if np.isfinite(value) else None
    return value
