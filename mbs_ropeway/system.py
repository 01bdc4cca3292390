"""``build(scenario)``: the Exudyn system of rope, tower and cabin with its sensors."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import exudyn as exu
import numpy as np
from exudyn import itemInterface as ei

from mbs_ropeway import carriage as carriage_module
from mbs_ropeway import geometry, shape
from mbs_ropeway.cabin import CabinItems, add_cabin, on_rope
from mbs_ropeway.carriage import CarriageItems
from mbs_ropeway.kink import KinkCompliance, kink_compliance
from mbs_ropeway.rope import RopeItems, add_rope, element_ends
from mbs_ropeway.supports import SupportItems, add_supports
from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import Scenario

OVT = exu.OutputVariableType


@dataclass
class System:
    """One assembled multibody system and the handles to read it."""

    sc: Any
    """exudyn.SystemContainer (must outlive mbs)."""
    mbs: Any
    """exudyn.MainSystem."""
    scenario: Scenario
    rope: RopeItems
    towers: list[SupportItems]
    """Every tower's items, left to right (scenario.towers)."""
    cabins: list[CabinItems]
    """The carriage of every cabin on the rope at the start, in cabin order (none for the "carriage" load)."""
    sensors: dict = field(default_factory=dict)
    """Sensor indices by name (lists for per-node and per-contact sensors)."""
    carriage: CarriageItems | None = None
    """The vehicle of the "carriage" load (``cabins`` is empty then)."""
    kink: KinkCompliance | None = None
    """The mesh's missing point compliance under an oscillator cabin (mbs.kink_compliance; None: off)."""

    @property
    def cabin(self) -> CabinItems | None:
        """The one cabin's carriage (None without a cabin on the rope); code that handles one cabin."""
        if len(self.cabins) > 1:
            raise ScenarioError(f"cabin: this part handles one cabin, the system has {len(self.cabins)}")
        return self.cabins[0] if self.cabins else None


def build(scenario: Scenario, settled: tuple[System, np.ndarray] | None = None) -> System:
    """Build and assemble the system in its start state (rope above the sheaves).

    ``settled`` = (a solved system of the same scenario, shift): each hinge moved by its shift (m of
    reference x, one per sheave left to right; geometry.shifted_mesh), the start state that
    system's: its rope's shape resampled on the new mesh, every tower body where it rests.
    """
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject(ei.ObjectGround())
    ground_coordinate = mbs.AddMarker(
        ei.MarkerNodeCoordinate(nodeNumber=mbs.AddNode(ei.NodePointGround()), coordinate=0)
    )
    previous, centres = None, None
    if settled is None:
        x_ref, moved = geometry.mesh(scenario)
        materials, start = geometry.hinge_materials(scenario), _start_state(scenario, x_ref)
    else:
        previous = settled[0]
        x_ref, moved, materials = geometry.shifted_mesh(scenario, settled[1])
        start = settled_state(previous, x_ref)
        centres = [_centres(previous, k) for k in range(len(scenario.towers))]
    hinges = moved if scenario.mbs.sheave_hinges else set()
    rope = add_rope(mbs, scenario, ground_coordinate, x_ref, start, hinges)
    ends = (start[:-1], start[1:])
    towers = add_supports(mbs, scenario, ground, ground_coordinate, rope, ends, materials, centres)
    if previous is not None:
        _take_bodies(mbs, previous, towers)
    cabins, vehicle = [], None
    kink = None
    if scenario.mbs.kink_compliance and {"oscillator", "mass"} & set(scenario.cabin_loads):
        kink = kink_compliance(rope, scenario.rope.tension, scenario.rope.bending_stiffness)
    for index, spec in enumerate(scenario.cabins):
        if not on_rope(scenario, index):
            continue
        x0 = spec.position
        at = np.array([x0, x0 + 1.0e-3])
        y0, y1 = shape.deflection(ends, rope.lengths, x_ref, at, rope.chord_slope)
        if spec.load == "carriage":
            slope = float((y1 - y0) / 1.0e-3)
            vehicle = carriage_module.add_carriage(mbs, scenario, ground_coordinate, rope, float(y0), slope)
        else:
            cabins.append(add_cabin(mbs, scenario, ground_coordinate, rope, float(y0), index, kink))
    system = System(sc, mbs, scenario, rope, towers, cabins, carriage=vehicle, kink=kink)
    system.sensors = _add_sensors(mbs, system)
    mbs.Assemble()
    return system


def _start_state(scenario: Scenario, x_ref: np.ndarray) -> np.ndarray:
    """The start string's state [x, y, x', y'] of every mesh point (geometry.start_shape): the slope
    per reference arc length along the chord, cos a (1, dw/dx)."""
    x_start, w0, slope0 = geometry.start_shape(scenario, x_ref)
    cos_a = 1.0 / scenario.rope.chord_factor
    return np.column_stack([x_start, w0, cos_a * np.ones_like(x_ref), cos_a * slope0])


def settled_state(system: System, x_ref: np.ndarray) -> np.ndarray:
    """The rope of ``system`` now at the materials ``x_ref`` (reference x, m): [x, y, x', y'] of each
    (m; slopes per reference arc length), from its elements' cubic shape."""
    q = np.array([system.mbs.GetNodeOutput(n, OVT.Coordinates) for n in system.rope.nodes])
    ends = element_ends(q, system.rope)
    old = system.rope.x_ref
    element = np.clip(np.searchsorted(old, x_ref, side="right") - 1, 0, len(old) - 2)
    lam = np.clip((x_ref - old[element]) / (old[element + 1] - old[element]), 0.0, 1.0)
    return np.column_stack(
        [
            shape.positions(ends, system.rope.lengths, element, lam),
            shape.slopes(ends, system.rope.lengths, element, lam),
        ]
    )


def _centres(system: System, tower: int) -> np.ndarray:
    """Sheave centres of tower ``tower`` of ``system`` now, m (mbs_ropeway.signals.tower_state)."""
    from mbs_ropeway.signals import tower_state  # signals imports this module

    return tower_state(system, tower)[1]


def _take_bodies(mbs, previous: System, towers: list[SupportItems]) -> None:
    """Start every tower body (beam, rocker, sprung sheave) where it rests in ``previous``."""
    for new, old in zip(towers, previous.towers):
        for node, before in zip(new.body_nodes, old.body_nodes):
            coordinates = previous.mbs.GetNodeOutput(before, OVT.Coordinates)
            mbs.SetNodeParameter(node, "initialCoordinates", [float(c) for c in coordinates])


def _add_sensors(mbs, system: System) -> dict:
    """In-memory sensors of everything the outputs need."""

    def node(n, what=OVT.Coordinates):
        return mbs.AddSensor(ei.SensorNode(nodeNumber=n, outputVariableType=what, storeInternal=True))

    def obj(o, what):
        return mbs.AddSensor(ei.SensorObject(objectNumber=o, outputVariableType=what, storeInternal=True))

    sensors = {
        "rope_nodes": [node(n) for n in system.rope.nodes],
        "anchors": {k: obj(o, OVT.Force) for k, o in system.rope.anchor_constraints.items()},
        "contacts": [
            [obj(c, OVT.ForceLocal) for c, _, _ in contacts] for items in system.towers for contacts in items.contacts
        ],
        "support_nodes": [node(n) for items in system.towers for n in items.body_nodes],
    }
    sensors["cabins"] = [
        {"carriage": node(c.carriage), "joint": obj(c.joint, OVT.Force)} | ({"cabin": node(c.cabin)} if c.cabin else {})
        for c in system.cabins
    ]
    if system.carriage is not None:
        sensors["vehicle"] = carriage_module.add_sensors(mbs, system.carriage)
    return sensors
