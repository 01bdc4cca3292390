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
from mbs_ropeway.rope import RopeItems, add_rope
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

    @property
    def cabin(self) -> CabinItems | None:
        """The one cabin's carriage (None without a cabin on the rope); code that handles one cabin."""
        if len(self.cabins) > 1:
            raise ScenarioError(f"cabin: this part handles one cabin, the system has {len(self.cabins)}")
        return self.cabins[0] if self.cabins else None


def build(scenario: Scenario) -> System:
    """Build and assemble the system in its start state (rope above the sheaves)."""
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject(ei.ObjectGround())
    ground_coordinate = mbs.AddMarker(
        ei.MarkerNodeCoordinate(nodeNumber=mbs.AddNode(ei.NodePointGround()), coordinate=0)
    )
    x_ref, moved = geometry.mesh(scenario)
    x_start, w0, slope0 = geometry.start_shape(scenario, x_ref)
    hinges = moved if scenario.mbs.sheave_hinges else set()
    rope = add_rope(mbs, scenario, ground_coordinate, x_ref, w0, slope0, hinges, x_start)
    # [x, y, x', y'] per reference arc length along the chord: cos a (1, dw/dx); both copies of a hinge alike
    cos_a = 1.0 / scenario.rope.chord_factor
    start = np.column_stack([x_start, w0, cos_a * np.ones_like(x_ref), cos_a * slope0])
    ends = (start[:-1], start[1:])
    towers = add_supports(mbs, scenario, ground, ground_coordinate, rope, ends)
    cabins, vehicle = [], None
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
            cabins.append(add_cabin(mbs, scenario, ground_coordinate, rope, float(y0), index))
    system = System(sc, mbs, scenario, rope, towers, cabins, carriage=vehicle)
    system.sensors = _add_sensors(mbs, system)
    mbs.Assemble()
    return system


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
