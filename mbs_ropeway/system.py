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
    cabin: CabinItems | None
    sensors: dict = field(default_factory=dict)
    """Sensor indices by name (lists for per-node and per-contact sensors)."""
    carriage: CarriageItems | None = None
    """The vehicle of the "carriage" load (``cabin`` is None then)."""


def build(scenario: Scenario) -> System:
    """Build and assemble the system in its start state (rope above the sheaves)."""
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject(ei.ObjectGround())
    ground_coordinate = mbs.AddMarker(
        ei.MarkerNodeCoordinate(nodeNumber=mbs.AddNode(ei.NodePointGround()), coordinate=0)
    )
    x_ref, moved = geometry.mesh(scenario)
    w0, slope0 = geometry.start_shape(scenario, x_ref)
    hinges = moved if scenario.mbs.sheave_hinges else set()
    rope = add_rope(mbs, scenario, ground_coordinate, x_ref, w0, slope0, hinges)
    # [x, y, x', y'] per reference arc length along the chord: cos a (1, dw/dx); both copies of a hinge alike
    cos_a = 1.0 / scenario.rope.chord_factor
    start = np.column_stack([x_ref, w0, cos_a * np.ones_like(x_ref), cos_a * slope0])
    ends = (start[:-1], start[1:])
    towers = add_supports(mbs, scenario, ground, ground_coordinate, rope, ends)
    cabin, vehicle = None, None
    if on_rope(scenario):
        x0 = scenario.cabin.position
        at = np.array([x0, x0 + 1.0e-3])
        y0, y1 = shape.deflection(ends, rope.lengths, x_ref, at, rope.chord_slope)
        if scenario.cabin.load == "carriage":
            slope = float((y1 - y0) / 1.0e-3)
            vehicle = carriage_module.add_carriage(mbs, scenario, ground_coordinate, rope, float(y0), slope)
        else:
            cabin = add_cabin(mbs, scenario, ground_coordinate, rope, float(y0))
    system = System(sc, mbs, scenario, rope, towers, cabin, carriage=vehicle)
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
    if system.cabin is not None:
        sensors["carriage"] = node(system.cabin.carriage)
        sensors["joint"] = obj(system.cabin.joint, OVT.Force)
        if system.cabin.cabin is not None:
            sensors["cabin"] = node(system.cabin.cabin)
    if system.carriage is not None:
        sensors["vehicle"] = carriage_module.add_sensors(mbs, system.carriage)
    return sensors
