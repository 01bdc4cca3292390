"""The ropeway scenario: a frozen dataclass tree loaded from TOML.

Conventions shared by every formulation: x runs along the span from the left
anchor (x = 0, y = 0) to the right anchor (x = L, y = rope.right_height); y is
up; the rope height w(x, t) is absolute (y = 0 at the left anchor, so it
includes the chord h x / L on an inclined span) and positive up; SI units
throughout. A sheave contact force is the magnitude of the sheave's force on
the rope (up; down for hold-down rollers, support.side = "below"), never
negative. The rocker angle phi is counter-clockwise positive (a heavier left
side gives phi > 0).

A scenario is validated once, in :func:`load_scenario` / :func:`from_dict`;
models receive a valid :class:`Scenario` and never re-check it. What only a
run of one family needs (its run rules and its size limits) is checked by
:func:`check_run` before that family runs.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ropeway_spec.battery import Level, beam_count, check_levels, roller_offsets
from ropeway_spec.errors import ScenarioError
from ropeway_spec.family import FamilyEntry, families, family
from ropeway_spec.tomlio import (
    apply_overrides,
    build,
    data_hash,
    fail_if,
    non_negative,
    one_of,
    positive,
    read_toml,
    set_dotted,
)

SUPPORT_TYPES = ("none", "fixed", "sprung", "rocker", "battery")
#: Support types whose sheaves sit on turning beams (Support.turns).
TURNING_TYPES = ("rocker", "battery")
LOAD_MODELS = ("none", "force", "mass", "oscillator", "carriage")
DRIVES = ("step", "ramp")
ANCHORS = ("fixed", "counterweight")
SIDES = ("above", "below")
#: The built-in scenarios (package data; a plain path: importlib.resources costs 0.2 s of start-up).
BUILTIN_FOLDER = Path(__file__).resolve().parent / "scenarios"


@dataclass(frozen=True)
class Rope:
    """The rope between the two anchors."""

    span: float = 100.0
    """Distance L between the anchors, m."""
    tension: float = 196200.0
    """Horizontal rope tension S, N."""
    mass_per_length: float = 6.4
    """Mass per unit length mu, kg/m."""
    damping: float = 0.0
    """Distributed viscous damping (force per length per velocity), N s/m^2."""
    axial_stiffness: float = 1.0e8
    """Axial stiffness EA, N (used by the elastic multibody rope)."""
    bending_stiffness: float = 100.0
    """Bending stiffness EI, N m^2."""
    right_anchor: str = "fixed"
    """"fixed" (pinned) or "counterweight" (slides horizontally under S)."""
    right_height: float = 0.0
    """Height h of the right anchor above the left one, m (an inclined chord from (0, 0) to (L, h)).

    The rope is a string about its chord with the horizontal tension S constant;
    ``mass_per_length`` and ``damping`` are per metre of rope, so per horizontal
    metre they are sqrt(1 + (h/L)^2) times larger (:attr:`chord_factor`);
    ``cabin.speed`` is the speed along the chord (the rope's line speed), so the
    cabin moves at dx/dt = speed / sqrt(1 + (h/L)^2) (:attr:`Scenario.horizontal_speed`)
    and distances along the rope are dx sqrt(1 + (h/L)^2); heights (support, w) stay absolute."""

    @property
    def chord_slope(self) -> float:
        """Slope h / L of the chord, 1."""
        return self.right_height / self.span

    @property
    def chord_factor(self) -> float:
        """Rope length per horizontal metre along the chord, sqrt(1 + (h/L)^2), 1 (exactly 1 when level)."""
        return math.hypot(1.0, self.chord_slope)  # hypot: no overflow for absurd heights


@dataclass(frozen=True)
class Support:
    """The tower: sheaves fixed, on vertical springs, on a rocker, or a roller battery."""

    type: str = "none"
    """"none", "fixed", "sprung", "rocker" or "battery"."""
    contact_stiffness: float = 1.0e6
    """Penalty stiffness of the rope-sheave contact, N/m."""
    contact_damping: float = 0.0
    """Contact damping while in contact, N s/m."""
    sheave_radius: float = 0.25
    """Sheave radius R, m."""
    sheave_x: tuple[float, ...] = ()
    """fixed/sprung: x of each sheave centre, m."""
    sheave_top: tuple[float, ...] = ()
    """fixed/sprung: height of each sheave's contact point, m: its top (side "below": its bottom;
    sprung: with no rope load)."""
    spring_stiffness: float | None = None
    """sprung: vertical spring stiffness of each sheave, N/m."""
    sheave_mass: float = 40.0
    """sprung/rocker/battery: mass of each sheave (roller), kg."""
    pivot: tuple[float, ...] | None = None
    """rocker/battery: pivot position [x, y] (of the top beam), m."""
    half_spacing: float | None = None
    """rocker: half the distance a between the sheave centres, m."""
    axle_height: float | None = None
    """rocker: height d of centre of mass and sheave axles above the pivot, m."""
    body_mass: float = 150.0
    """rocker: mass of the rocker body without sheaves, kg."""
    body_inertia: float = 400.0
    """rocker: body inertia about its centre of mass, kg m^2."""
    pivot_damping: float = 0.0
    """rocker: rotational viscous damper at the pivot, N m s/rad (moment -c phi')."""
    level: tuple[Level, ...] = ()
    """battery: the levels of beams, top beam first ([[support.level]], ropeway_spec.battery)."""
    ground_height: float | None = None
    """Height of the ground under the tower, m (absolute y; None: not given). Only checked: a carriage
    whose cabin would pass below it at this tower gets a warning (validation.validity, rule "hanger")."""
    side: str = "above"
    """"above" (the rope rests on the sheaves, which push it up) or "below" (hold-down rollers of a
    compression tower: the rope runs under them, the contact is each roller's bottom, and the roller
    pushes the rope down; the rope may drop away from it). Sheave forces are reported as magnitudes."""

    @property
    def sheave_count(self) -> int:
        """Number of sheaves (two on a rocker, 2^levels in a battery)."""
        if self.type == "rocker":
            return 2
        if self.type == "battery":
            return 2 ** len(self.level)
        return 0 if self.type == "none" else len(self.sheave_x)

    @property
    def beam_count(self) -> int:
        """Number of turning beams: 1 for a rocker, 2^levels - 1 in a battery, else 0."""
        if self.type == "battery":
            return beam_count(len(self.level))
        return 1 if self.type == "rocker" else 0

    @property
    def has_rocker_angle(self) -> bool:
        """Whether the support is one turning beam (a rocker or a one-level battery): ``rocker_angle``."""
        return self.beam_count == 1

    @property
    def turns(self) -> bool:
        """Whether its sheaves sit on beams that turn about a pivot (a rocker or a battery): they carry their
        own weight, and their contact points move along the rope as the beams turn."""
        return self.type in TURNING_TYPES

    @property
    def side_sign(self) -> float:
        """+1 for sheaves under the rope (side "above"), -1 for hold-down rollers over it (side "below")."""
        return -1.0 if self.side == "below" else 1.0

    def roller_x(self) -> list[float]:
        """x of every sheave (roller) centre with the beams level, left to right, m (nothing for "none")."""
        if self.turns and self.pivot is not None and len(self.pivot) == 2:
            if self.type == "rocker":
                a = self.half_spacing or 0.0
                return [self.pivot[0] - a, self.pivot[0] + a]
            return [self.pivot[0] + x for x in roller_offsets(self.level)]
        return list(self.sheave_x) if self.type in ("fixed", "sprung") else []

    @property
    def pivot_inertia(self) -> float:
        """Rocker inertia about the pivot, kg m^2 (sheaves as point masses)."""
        a, d = self.half_spacing or 0.0, self.axle_height or 0.0
        return self.body_inertia + self.body_mass * d**2 + 2 * self.sheave_mass * (a**2 + d**2)


@dataclass(frozen=True)
class Cabin:
    """The vehicle travelling along the rope.

    Several cabins (``Scenario.cabins``): ``[[cabin]]`` tables, or one ``[cabin]`` table with
    ``count`` (cabins, 1 to 100) and ``headway`` (m, > 0): cabin k (1-based) at ``position - (k - 1)
    headway``, every cabin on the span at the start (:func:`_cabins`)."""

    load: str = "none"
    """"none", "force" (moving weight), "mass" (inertial), "oscillator" (sprung), "carriage"
    (the cable-way vehicle: trolley, sprung bearing, swinging cabin, towed from a drive point)."""
    mass: float = 400.0
    """Cabin mass, kg (carriage: the cabin body m3 alone)."""
    position: float = 0.0
    """Static position and start of the run, m along the span."""
    speed: float = 0.0
    """Travel speed, m/s (the cabin leaves the rope at the right anchor)."""
    suspension_stiffness: float = 1.0e6
    """oscillator: suspension spring stiffness k_R, N/m."""
    trolley_mass: float = 50.0
    """carriage: trolley mass m1 (rides on the rope), kg."""
    bearing_mass: float = 10.0
    """carriage: bearing mass m2 (slides along the rope normal at the trolley), kg."""
    cabin_inertia: float = 300.0
    """carriage: cabin inertia I3 about its centre of mass, kg m^2 (the cabin's mass is ``mass``, m3)."""
    hanger_length: float = 2.0
    """carriage: distance l from the hinge on the bearing to the cabin's centre of mass, m."""
    bearing_offset: float = 0.6
    """carriage: distance r from the rope to the bearing at zero spring deflection, along the normal, m."""
    bearing_stiffness: float = 8.0e4
    """carriage: bearing spring cf along the rope normal, N/m."""
    bearing_damping: float = 1.0e3
    """carriage: bearing damper d, N s/m."""
    swing_damping: float = 800.0
    """carriage: rotational damper Dbeta at the hinge, N m s/rad."""
    towing_stiffness: float = 5.0e4
    """carriage: towing rope spring cs from the trolley to the drive point, N/m."""
    drive: str = "step"
    """carriage: "step" (the drive point moves at ``speed`` from t = 0) or "ramp" (speed rises
    linearly to ``speed`` over ``ramp_time``)."""
    ramp_time: float = 1.0
    """carriage, drive = "ramp": time to reach ``speed``, s."""
    trolley_wheelbase: float = 0.5
    """carriage: distance b between the trolley's two wheels on the rope, m (>= 0).
    The trolley's axis is the chord between its wheels, the bearing's guide its
    normal and the towing force acts along it. A guide turned with the rope's
    slope at a single point makes the rope carry the couple of the guide's
    lateral force, and a string has no rotational stiffness at a point; two
    wheels b apart turn that couple into two vertical forces, which it carries.
    b sets how far the guide tilts under the cabin's inertial moment: 0.25 m and
    1 m move the carriage scenario's signals by up to 13 % of their peaks
    (README). 0: a point trolley (each formulation says how it treats it)."""


@dataclass(frozen=True)
class Simulation:
    """Time span and output sampling of a dynamic run."""

    duration: float = 5.0
    """Simulated time, s."""
    output_step: float = 0.002
    """Output sampling interval, s."""
    gravity: float = 9.81
    """Gravitational acceleration, m/s^2."""


@dataclass(frozen=True)
class Output:
    """What is recorded besides the standard signals."""

    probes: tuple[float, ...] = ()
    """Fixed points x where w(t) is recorded, m."""
    map_points: int = 201
    """Points of the x grid of the space-time deflection map."""
    static_points: int = 1001
    """Points of the uniform part of the static deflection grid."""


@dataclass(frozen=True)
class Scenario:
    """One ropeway scenario, as resolved with defaults.

    The tables of the physics are fields; each model family's own settings
    table (``[galerkin]``, ``[mbs]``, see :mod:`ropeway_spec.family`) is held in
    ``models`` and read as an attribute: ``scenario.galerkin.modes``.
    """

    rope: Rope = field(default_factory=Rope)
    towers: tuple[Support, ...] = field(default_factory=lambda: (Support(),))
    """The towers, left to right: one ``[support]`` table, or an array of tables ``[[support]]`` (one per
    tower, each of any type; their sheaves numbered left to right over all towers, their beams tower by
    tower, level by level, left to right)."""
    cabins: tuple[Cabin, ...] = field(default_factory=lambda: (Cabin(),))
    """The cabins: one ``[cabin]`` table, an array of tables ``[[cabin]]`` (one per cabin, each with its own
    load model, mass, position and speed), or ``cabin.count`` equal cabins ``cabin.headway`` apart behind
    the first (:func:`_cabins`); numbered in that order (cabin 1 first; a train: the leading cabin)."""
    simulation: Simulation = field(default_factory=Simulation)
    output: Output = field(default_factory=Output)
    models: tuple[tuple[str, Any], ...] = field(default_factory=lambda: default_models())
    """(table name, settings) of every installed family, in family order."""
    name: str = "custom"
    """Name of the scenario (the built-in's name or the file stem)."""

    def __getattr__(self, table: str) -> Any:
        # only called when normal lookup fails: a family's settings table
        for key, settings in self.__dict__.get("models", ()):
            if key == table:
                return settings
        raise AttributeError(f"scenario has no table {table!r}")

    @property
    def cabin(self) -> Cabin:
        """The one cabin of a single-cabin scenario (code that handles one cabin reads it here).

        Raises ScenarioError (one line) for a scenario with several cabins: such code must loop over
        :attr:`cabins`."""
        if len(self.cabins) != 1:
            raise ScenarioError(f"cabin: this part handles one cabin, the scenario has {len(self.cabins)} ([[cabin]])")
        return self.cabins[0]

    def cabin_key(self, index: int) -> str:
        """The key prefix of cabin ``index`` (0-based) in messages: ``cabin``, or ``cabin[i]`` among several."""
        return "cabin" if len(self.cabins) == 1 else f"cabin[{index}]"

    @property
    def has_cabin(self) -> bool:
        """Whether the scenario has a cabin (a load model other than "none")."""
        return any(c.load != "none" for c in self.cabins)

    @property
    def cabin_loads(self) -> tuple[str, ...]:
        """The load model of every cabin, in cabin order."""
        return tuple(c.load for c in self.cabins)

    @property
    def horizontal_speed(self) -> float:
        """dx/dt of the one cabin (and of the carriage's drive point), m/s: ``cabin.speed`` is along the chord."""
        return self.cabin.speed / self.rope.chord_factor

    @property
    def horizontal_speeds(self) -> tuple[float, ...]:
        """dx/dt of every cabin, m/s (``speed`` along the chord over sqrt(1 + (h/L)^2))."""
        return tuple(c.speed / self.rope.chord_factor for c in self.cabins)

    @property
    def support(self) -> Support:
        """The one tower of a single-tower scenario (code that handles one tower reads it here).

        Raises ScenarioError (one line) for a scenario with several towers: such code must loop over
        :attr:`towers`."""
        if len(self.towers) != 1:
            raise ScenarioError(
                f"support: this part handles one tower, the scenario has {len(self.towers)} ([[support]])"
            )
        return self.towers[0]

    @property
    def sheave_count(self) -> int:
        """Number of sheaves (rollers) over all towers."""
        return sum(t.sheave_count for t in self.towers)

    @property
    def beam_count(self) -> int:
        """Number of turning beams over all towers (rockers and battery beams)."""
        return sum(t.beam_count for t in self.towers)

    @property
    def has_rocker_angle(self) -> bool:
        """Exactly one turning beam in the whole scenario: its angle is ``rocker_angle`` (else ``beam<j>_angle``)."""
        return self.beam_count == 1

    @property
    def one_rocker(self) -> bool:
        """The scenario's one turning beam is a rocker (``support.type = "rocker"``): its rocker angle is
        compared and checked as the rocker's (a one-level battery is not, as ever)."""
        return self.beam_count == 1 and any(t.type == "rocker" for t in self.towers)

    @property
    def has_support(self) -> bool:
        """Whether any tower has sheaves (support type other than "none")."""
        return any(t.type != "none" for t in self.towers)

    def tower_key(self, index: int) -> str:
        """The key prefix of tower ``index`` (0-based) in messages: ``support``, or ``support[i]`` among several."""
        return "support" if len(self.towers) == 1 else f"support[{index}]"

    def roller_towers(self) -> list[tuple[int, int]]:
        """(tower, roller within the tower), both 1-based, of every sheave, left to right over all towers."""
        return [(i + 1, k + 1) for i, t in enumerate(self.towers) for k in range(t.sheave_count)]

    def beam_towers(self) -> list[tuple[int, int]]:
        """(tower, beam within the tower), both 1-based, of every beam, in the order of ``beam_angles``."""
        return [(i + 1, k + 1) for i, t in enumerate(self.towers) for k in range(t.beam_count)]

    @property
    def wave_speed(self) -> float:
        """Horizontal speed of transverse waves c = sqrt(S / (mu sqrt(1 + (h/L)^2))), m/s (sqrt(S/mu) when level)."""
        return math.sqrt(self.rope.tension / (self.rope.mass_per_length * self.rope.chord_factor))

    def to_dict(self, with_name: bool = True) -> dict[str, Any]:
        """The resolved scenario as plain data (tuples as lists), one key per table (and ``name``)."""
        data: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            if f.name == "towers":  # one tower: the [support] table as ever (the same hash); several: [[support]]
                towers = [dataclasses.asdict(t) for t in self.towers]
                data["support"] = towers[0] if len(towers) == 1 else towers
            elif f.name == "cabins":  # one cabin: the [cabin] table as ever (the same hash); several: [[cabin]]
                cabins = [dataclasses.asdict(c) for c in self.cabins]
                data["cabin"] = cabins[0] if len(cabins) == 1 else cabins
            elif f.name not in ("models", "name"):
                data[f.name] = dataclasses.asdict(getattr(self, f.name))
        data |= {key: dataclasses.asdict(settings) for key, settings in self.models}
        if with_name:
            data["name"] = self.name
        return json.loads(json.dumps(data))

    def hash(self) -> str:
        """SHA-256 (first 16 hex digits) of the resolved scenario without its name.

        The name is a label: a copy of a scenario under another name has the
        same hash (and reuses its cached runs).
        """
        return data_hash(self.to_dict(with_name=False))

    def replace(self, **tables: Any) -> Scenario:
        """A copy with whole tables replaced (``scenario.replace(cabin=...)``, ``galerkin=...``)."""
        own = {k: v for k, v in tables.items() if k not in dict(self.models)}
        if "support" in own:  # the one tower of a single-tower scenario
            own["towers"] = (own.pop("support"),)
        if "cabin" in own:  # the one cabin of a single-cabin scenario
            own["cabins"] = (own.pop("cabin"),)
        models = tuple((key, tables.get(key, settings)) for key, settings in self.models)
        return dataclasses.replace(self, models=models, **own)

    def with_values(self, **dotted: Any) -> Scenario:
        """The scenario with dotted keys set (``with_values(**{"cabin.mass": 800})``), validated."""
        data = self.to_dict()
        for key, value in dotted.items():
            set_dotted(data, key.split("."), value)
        return from_dict(data, source=f"{self.name} variant")


def default_models() -> tuple[tuple[str, Any], ...]:
    """Every installed family's settings table at its defaults, in family order."""
    return tuple((e.table_name, e.settings()) for e in families().values() if e.settings is not None)


def builtin_names() -> list[str]:
    """Names of the built-in scenarios shipped as package data."""
    folder = BUILTIN_FOLDER
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_scenario(source: str | Path | None = None, overrides: list[str] | None = None) -> Scenario:
    """Load a scenario by built-in name or TOML path, apply overrides, validate.

    ``source=None`` gives the built-in ``reference`` scenario. Raises
    :class:`ScenarioError` naming every bad key.
    """
    source = "reference" if source is None else source
    path, name = _locate(source)
    data = apply_overrides(read_toml(path), overrides or [])
    data.setdefault("name", name)
    return from_dict(data, source=str(source))


def _locate(source: str | Path) -> tuple[Path, str]:
    text = str(source)
    if text in builtin_names():
        return BUILTIN_FOLDER / f"{text}.toml", text
    path = Path(text)
    if path.suffix != ".toml" and not path.exists():
        raise ScenarioError(f"scenario {text!r} is neither a built-in ({', '.join(builtin_names())}) nor a file")
    return path, path.stem


def from_dict(data: dict[str, Any], source: str = "scenario") -> Scenario:
    """Build and validate a Scenario from plain data."""
    problems: list[str] = []
    tables = families()
    own = {entry.table_name: entry for entry in tables.values() if entry.settings is not None}
    physics = {
        k: v for k, v in data.items() if k not in own and k not in ("models", "support", "towers", "cabin", "cabins")
    }
    for key in ("models", "towers", "cabins"):
        if key in data:
            problems.append(f"{key}: unknown key")
    scenario = build(Scenario, physics, "", problems)
    if "support" in data:
        scenario = dataclasses.replace(scenario, towers=_towers(data["support"], problems))
    if "cabin" in data:
        scenario = dataclasses.replace(scenario, cabins=_cabins(data["cabin"], problems))
    models = tuple((key, _settings(entry, data.get(key, {}), problems)) for key, entry in own.items())
    scenario = dataclasses.replace(scenario, models=models)
    problems.extend(check(scenario, own))  # bad-typed values were left at defaults
    fail_if(problems, source)
    return scenario


def _towers(table: Any, problems: list[str]) -> tuple[Support, ...]:
    """The towers of the ``support`` key: one table, or an array of tables (one per tower)."""
    if isinstance(table, list | tuple):
        if not table:
            problems.append("support: an array of towers needs at least one table ([[support]])")
            return (Support(),)
        if len(table) == 1:  # [[support]] with one table is the one tower
            return (build(Support, table[0], "support", problems),)
        return tuple(build(Support, item, f"support[{i}]", problems) for i, item in enumerate(table))
    return (build(Support, table, "support", problems),)


#: The keys of a single ``[cabin]`` table that make a train of equal cabins (not Cabin fields).
TRAIN_KEYS = ("count", "headway")
#: Most cabins of a train (``cabin.count``): every cabin is a point force of each step.
MAX_TRAIN = 100


def _cabins(table: Any, problems: list[str]) -> tuple[Cabin, ...]:
    """The cabins of the ``cabin`` key: one table (with ``count`` and ``headway``: a train), or an array of tables."""
    if isinstance(table, list | tuple):
        if not table:
            problems.append("cabin: an array of cabins needs at least one table ([[cabin]])")
            return (Cabin(),)
        if len(table) == 1:  # [[cabin]] with one table is the one cabin
            return (build(Cabin, table[0], "cabin", problems),)
        return tuple(build(Cabin, item, f"cabin[{i}]", problems) for i, item in enumerate(table))
    if not isinstance(table, dict) or not any(k in table for k in TRAIN_KEYS):
        return (build(Cabin, table, "cabin", problems),)
    first = build(Cabin, {k: v for k, v in table.items() if k not in TRAIN_KEYS}, "cabin", problems)
    count, headway = _train(table, problems)
    if count <= 1:
        return (first,)
    back = first.position - (count - 1) * headway
    if back < 0.0:  # every cabin starts on the span
        problems.append(
            f"cabin.headway: {count} cabins {headway:g} m apart make a train {(count - 1) * headway:g} m long, longer "
            f"than the {first.position:g} m from its first cabin (cabin.position) back to the left anchor "
            "(every cabin starts on the span)"
        )
        return (first,)
    return tuple(dataclasses.replace(first, position=first.position - k * headway) for k in range(count))


def _train(table: dict[str, Any], problems: list[str]) -> tuple[int, float]:
    """(count, headway) of a train table; (1, 0) after a problem."""
    count, headway = table.get("count", 1), table.get("headway")
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= MAX_TRAIN:
        problems.append(f"cabin.count: must be an integer from 1 to {MAX_TRAIN}, got {count!r}")
        return 1, 0.0
    if count == 1:
        return 1, 0.0
    if headway is None:
        problems.append(f"cabin.headway: required with cabin.count = {count} (the distance between cabins, m)")
        return 1, 0.0
    if isinstance(headway, bool) or not isinstance(headway, int | float) or not math.isfinite(headway) or headway <= 0:
        problems.append(f"cabin.headway: must be a number > 0, got {headway!r}")
        return 1, 0.0
    return count, float(headway)


def _settings(entry: FamilyEntry, table: Any, problems: list[str]) -> Any:
    return build(entry.settings, table, entry.table_name, problems)  # type: ignore[arg-type]


def check(s: Scenario, own: dict[str, FamilyEntry] | None = None) -> list[str]:
    """Every range and consistency problem of a well-typed scenario."""
    own = own if own is not None else {e.table_name: e for e in families().values() if e.settings is not None}
    problems = [
        *_check_name(s.name),
        *_check_rope(s.rope),
        *_check_towers(s),
        *_check_cabins(s),
        *_check_simulation(s.simulation),
        *_check_output(s.output, s.rope.span),
    ]
    if not problems and s.cabins[0].load == "carriage":  # (a carriage is always the only cabin)
        problems += _check_carriage_travel(s)
    for key, entry in own.items():
        if entry.check is not None:
            problems += entry.check(getattr(s, key), s)
    return problems


def check_run(scenario: Scenario, model: str, kind: str = "dynamic", allow_large: bool = False) -> None:
    """Raise a one-line ScenarioError unless family ``model`` may run ``scenario``.

    The family's run rules (which another family's run never sees) and its
    size estimate against ropeway_spec.limits; ``kind`` is "static" or "dynamic".
    """
    fail_if(family(model).run_problems(scenario, kind, allow_large), scenario.name)


#: Longest scenario name, characters (it becomes part of a folder name).
NAME_LENGTH = 100


def _check_name(name: str) -> list[str]:
    """The name goes into default output folders (results/<command>-<name>): one plain path component."""
    if not name or len(name) > NAME_LENGTH:
        return [f"name: must be 1 to {NAME_LENGTH} characters, got {len(name)}"]
    bad = sorted({c for c in name if c in "/\\" or not c.isprintable()})
    if bad:
        return [f"name: {name!r} contains {', '.join(map(repr, bad))}; a name is one plain folder-name part"]
    return []


def _safe_wave_speed(r: Rope) -> float:
    """The wave speed along the rope (cabin.speed's direction), m/s: the horizontal one times the chord factor."""
    ok = r.tension > 0 and r.mass_per_length > 0 and r.span > 0
    return math.sqrt(r.tension * r.chord_factor / r.mass_per_length) if ok else math.inf


def _check_rope(r: Rope) -> list[str]:
    problems = [
        *positive("rope.span", r.span),
        *positive("rope.tension", r.tension),
        *positive("rope.mass_per_length", r.mass_per_length),
        *non_negative("rope.damping", r.damping),
        *positive("rope.axial_stiffness", r.axial_stiffness),
        *non_negative("rope.bending_stiffness", r.bending_stiffness),
        *one_of("rope.right_anchor", r.right_anchor, ANCHORS),
    ]
    if r.span > 0 and abs(r.right_height) > r.span:  # (a non-finite height is refused on reading)
        problems.append(
            f"rope.right_height: |{r.right_height}| m is more than the span {r.span} m (a chord slope above 1)"
        )
    return problems


_TYPE_KEYS = {
    "fixed": {"sheave_x", "sheave_top"},
    "sprung": {"sheave_x", "sheave_top", "spring_stiffness", "sheave_mass"},
    "rocker": {"pivot", "half_spacing", "axle_height", "body_mass", "body_inertia", "sheave_mass", "pivot_damping"},
    "battery": {"pivot", "sheave_mass", "level"},
}


def _check_towers(s: Scenario) -> list[str]:
    """Every tower on its own, then (several towers) their order and clearance along the span."""
    problems = [p for i, t in enumerate(s.towers) for p in _check_support(t, s.rope.span, s.tower_key(i))]
    if len(s.towers) == 1 or problems:
        return problems
    for i, t in enumerate(s.towers):
        if t.type == "none":
            problems.append(f'support[{i}].type: "none" cannot be one of several towers (leave the table out)')
    return problems or _check_tower_order(s.towers)


def _placement_key(t: Support) -> str:
    """The key that places a tower's rollers along the span."""
    return "sheave_x" if t.type in ("fixed", "sprung") else "pivot"


def _check_tower_order(towers: tuple[Support, ...]) -> list[str]:
    """Towers left to right, the rollers of neighbouring towers at least two radii apart (beams level)."""
    problems = []
    for i in range(1, len(towers)):
        left, right = towers[i - 1].roller_x(), towers[i].roller_x()
        gap, clear = right[0] - left[-1], towers[i - 1].sheave_radius + towers[i].sheave_radius
        if gap < clear:
            problems.append(
                f"support[{i}].{_placement_key(towers[i])}: its first roller at x = {right[0]:.4g} m "
                + ("crosses" if gap < 0 else "overlaps")
                + f" tower support[{i - 1}]'s last at {left[-1]:.4g} m (centres {gap:.4g} m apart with the beams "
                f"level, need {clear:.4g} m, the two radii; towers go left to right)"
            )
    return problems


def _check_support(p: Support, span: float, key: str = "support") -> list[str]:
    problems = one_of(f"{key}.type", p.type, SUPPORT_TYPES)
    if problems or p.type == "none":
        return problems
    problems += positive(f"{key}.contact_stiffness", p.contact_stiffness)
    problems += non_negative(f"{key}.contact_damping", p.contact_damping)
    problems += positive(f"{key}.sheave_radius", p.sheave_radius)
    problems += one_of(f"{key}.side", p.side, SIDES)
    problems += _foreign_keys(p, key)
    if p.type in ("fixed", "sprung"):
        problems += _check_sheave_list(p, span, key)
    if p.type == "sprung":
        problems += positive(f"{key}.spring_stiffness", p.spring_stiffness)
        problems += positive(f"{key}.sheave_mass", p.sheave_mass)
    if p.type == "rocker":
        problems += _check_rocker(p, span, key)
    if p.type == "battery":
        problems += _check_battery(p, span, key)
    return problems + _check_ground(p, key)


def _check_ground(p: Support, key: str) -> list[str]:
    """The ground lies below the tower's sheaves (their lowest top, or the pivot)."""
    if p.ground_height is None:
        return []
    tops = [*p.sheave_top] if p.type in ("fixed", "sprung") else [*(p.pivot or ())][1:2]
    if tops and p.ground_height >= min(tops):
        return [f"{key}.ground_height: {p.ground_height} m is not below the tower's sheaves (at {min(tops)} m)"]
    return []


def _foreign_keys(p: Support, key: str = "support") -> list[str]:
    """Type-specific keys set for another support type are mistakes."""
    defaults = Support()
    used = _TYPE_KEYS[p.type]
    foreign = set().union(*_TYPE_KEYS.values()) - used
    return [
        f"{key}.{name}: not used by support type {p.type!r}"
        for name in sorted(foreign)
        if getattr(p, name) != getattr(defaults, name)
    ]


def _check_sheave_list(p: Support, span: float, key: str = "support") -> list[str]:
    if not p.sheave_x:
        return [f"{key}.sheave_x: required for support type {p.type!r}"]
    problems = []
    if len(p.sheave_top) != len(p.sheave_x):
        problems.append(f"{key}.sheave_top: needs one height per sheave ({len(p.sheave_x)}), got {len(p.sheave_top)}")
    for i, x in enumerate(p.sheave_x):
        if not 0 < x < span:
            problems.append(f"{key}.sheave_x[{i}]: {x} m is outside the span (0, {span})")
    if any(b <= a for a, b in zip(p.sheave_x, p.sheave_x[1:])):
        problems.append(f"{key}.sheave_x: sheave positions must increase")
    elif len(p.sheave_top) == len(p.sheave_x):
        problems += _overlaps(p, key)
    return problems


def _overlaps(p: Support, key: str = "support") -> list[str]:
    """Neighbouring sheaves (circles of radius R below their tops) must not overlap."""
    problems = []
    for i in range(len(p.sheave_x) - 1):
        gap = math.hypot(p.sheave_x[i + 1] - p.sheave_x[i], p.sheave_top[i + 1] - p.sheave_top[i])
        if gap < 2 * p.sheave_radius:
            problems.append(
                f"{key}.sheave_x: sheaves {i} and {i + 1} overlap (centres {gap:.4g} m apart, "
                f"less than two sheave radii, {2 * p.sheave_radius:.4g} m)"
            )
    return problems


def _check_rocker(p: Support, span: float, key: str = "support") -> list[str]:
    problems = []
    if p.pivot is None or len(p.pivot) != 2:
        return [f"{key}.pivot: required for a rocker as [x, y]"]
    if p.half_spacing is None or p.axle_height is None:
        missing = [k for k in ("half_spacing", "axle_height") if getattr(p, k) is None]
        return [f"{key}.{k}: required for a rocker" for k in missing]
    problems += positive(f"{key}.half_spacing", p.half_spacing)
    if 0 < p.half_spacing < p.sheave_radius:
        problems.append(
            f"{key}.half_spacing: {p.half_spacing} m is below the sheave radius {p.sheave_radius} m "
            "(the two rocker sheaves overlap)"
        )
    for side, x in (("left", p.pivot[0] - p.half_spacing), ("right", p.pivot[0] + p.half_spacing)):
        if not 0 < x < span:
            problems.append(f"{key}.pivot: the {side} sheave at x = {x} m is outside the span (0, {span})")
    problems += non_negative(f"{key}.body_mass", p.body_mass)
    problems += non_negative(f"{key}.body_inertia", p.body_inertia)
    problems += non_negative(f"{key}.sheave_mass", p.sheave_mass)
    problems += non_negative(f"{key}.pivot_damping", p.pivot_damping)
    if not problems and p.pivot_inertia <= 0:
        problems.append(f"{key}.body_inertia: the rocker has no inertia about its pivot")
    return problems


def _check_battery(p: Support, span: float, key: str = "support") -> list[str]:
    if p.pivot is None or len(p.pivot) != 2:
        return [f"{key}.pivot: required for a battery as [x, y]"]
    problems = non_negative(f"{key}.sheave_mass", p.sheave_mass)
    if p.sheave_radius > 0:
        problems += check_levels(p.level, p.pivot[0], p.sheave_radius, span, key)
    return problems


def _check_cabins(s: Scenario) -> list[str]:
    """Every cabin on its own, then (several cabins) their loads and that no two meet on the rope."""
    wave = _safe_wave_speed(s.rope)
    problems = [
        f'cabin[{i}].load: "{c.load}" cannot be one of several cabins (several cabins carry the '
        '"force", "mass" and "oscillator" loads)'
        for i, c in enumerate(s.cabins)
        if len(s.cabins) > 1 and c.load in ("none", "carriage")
    ]
    if problems:
        return problems
    problems = [p for i, c in enumerate(s.cabins) for p in _check_cabin(c, s.rope.span, wave, s.cabin_key(i))]
    if len(s.cabins) == 1 or problems:
        return problems
    return _check_cabin_meetings(s)


def _check_cabin_meetings(s: Scenario) -> list[str]:
    """No two cabins at the same place: at the start, or later on the rope within the run (one catching up)."""
    span, duration, speeds = s.rope.span, s.simulation.duration, s.horizontal_speeds
    for j in range(1, len(s.cabins)):
        for i in range(j):
            a, b = s.cabins[i], s.cabins[j]
            if a.position == b.position:
                return [
                    f"cabin[{j}].position: cabin[{j}] starts at the same place as cabin[{i}] (x = {b.position:g} m)"
                ]
            closing = (speeds[j] - speeds[i]) * math.copysign(1.0, a.position - b.position)
            if closing <= 0.0:
                continue
            meet = abs(a.position - b.position) / closing
            where = a.position + speeds[i] * meet
            if where < span and meet <= duration:
                return [
                    f"cabin[{j}].speed: cabin[{j}] at {b.speed:g} m/s reaches cabin[{i}] at {a.speed:g} m/s at x = "
                    f"{where:.4g} m, t = {meet:.4g} s, on the rope within the run (two cabins at the same place)"
                ]
    return []


def _check_cabin(c: Cabin, span: float, wave_speed: float, key: str = "cabin") -> list[str]:
    problems = one_of(f"{key}.load", c.load, LOAD_MODELS)
    if problems or c.load == "none":
        return problems
    problems += positive(f"{key}.mass", c.mass)
    if not 0 <= c.position <= span:
        problems.append(f"{key}.position: {c.position} m is outside the span [0, {span}]")
    problems += non_negative(f"{key}.speed", c.speed)
    if c.speed >= wave_speed:
        problems.append(
            f"{key}.speed: {c.speed} m/s is at or above the rope's wave speed along it "
            f"sqrt(S sqrt(1 + (h/L)^2) / mu) = {wave_speed:.4g} m/s"
        )
    if c.load == "oscillator":
        problems += positive(f"{key}.suspension_stiffness", c.suspension_stiffness)
    if c.load == "carriage":
        problems += _check_carriage(c, span, key)
    return problems


def _check_carriage(c: Cabin, span: float, key: str = "cabin") -> list[str]:
    problems = [
        *positive(f"{key}.trolley_mass", c.trolley_mass),
        *positive(f"{key}.bearing_mass", c.bearing_mass),
        *positive(f"{key}.cabin_inertia", c.cabin_inertia),
        *positive(f"{key}.hanger_length", c.hanger_length),
        *non_negative(f"{key}.bearing_offset", c.bearing_offset),
        *positive(f"{key}.bearing_stiffness", c.bearing_stiffness),
        *non_negative(f"{key}.bearing_damping", c.bearing_damping),
        *non_negative(f"{key}.swing_damping", c.swing_damping),
        *positive(f"{key}.towing_stiffness", c.towing_stiffness),
        *one_of(f"{key}.drive", c.drive, DRIVES),
        *non_negative(f"{key}.trolley_wheelbase", c.trolley_wheelbase),
    ]
    if c.drive == "ramp":
        problems += positive(f"{key}.ramp_time", c.ramp_time)
    if not problems and not 0 < c.position < span:
        problems.append(f"{key}.position: a carriage needs rope on both sides, got {c.position} m on a {span} m span")
    return problems


def _check_carriage_travel(s: Scenario) -> list[str]:
    """The carriage never leaves the rope (no model lets it): its drive point's travel over the run
    must end with the front wheel short of the right anchor."""
    c = s.cabin
    lag = 0.5 * c.ramp_time if c.drive == "ramp" else 0.0
    end = c.position + s.horizontal_speed * max(0.0, s.simulation.duration - lag)
    if end + 0.5 * c.trolley_wheelbase < s.rope.span:
        return []
    return [
        f"simulation.duration: the carriage's drive point would reach x = {end:.4g} m in {s.simulation.duration} s, "
        f"leaving no rope ahead of the trolley on the {s.rope.span} m span (the carriage does not leave the rope)"
    ]


def _check_simulation(s: Simulation) -> list[str]:
    problems = positive("simulation.duration", s.duration)
    problems += positive("simulation.output_step", s.output_step)
    problems += positive("simulation.gravity", s.gravity)
    if not problems and s.output_step > s.duration:
        problems.append(f"simulation.output_step: {s.output_step} s is longer than the duration")
    return problems


def _check_output(o: Output, span: float) -> list[str]:
    problems = [
        f"output.probes[{i}]: {x} m is outside the span (0, {span})" for i, x in enumerate(o.probes) if not 0 < x < span
    ]
    if o.map_points < 2:
        problems.append(f"output.map_points: must be >= 2, got {o.map_points}")
    if o.static_points < 2:
        problems.append(f"output.static_points: must be >= 2, got {o.static_points}")
    return problems
