"""The cabin: a carriage that slides along the cable, and the load it carries.

The carriage is a light mass point held on the rope's centre line by an
ObjectJointSliding2D (frictionless along the rope, two-sided across it, as a
grip is) and driven in x by a CoordinateConstraint: at position level for the
static solve, at velocity level (dx/dt = speed) for the run. Load models:
"force" the weight m g on the carriage (no cabin inertia), "mass" the
carriage itself carries m (with mbs.kink_compliance: 1 %, the rest hangs on the mesh's missing
compliance, mbs_ropeway.kink), "oscillator" a second mass point whose x follows
the carriage and whose y hangs on a zero-length spring k_R below it (in series with that compliance).
Several cabins (``Scenario.cabins``): one carriage, joint, drive and load per
cabin on the rope, each leaving at its own time (mbs_ropeway.dynamics).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from exudyn import itemInterface as ei

from mbs_ropeway.kink import KinkCompliance
from mbs_ropeway.rope import RopeItems, add_sliding_joint, coordinate_marker
from ropeway_spec.scenario import Scenario


@dataclass
class CabinItems:
    """Exudyn indices of the carriage and cabin."""

    carriage: int
    """NodePoint2D of the carriage (on the rope)."""
    cabin: int | None
    """NodePoint2D of the sprung cabin mass (oscillator only)."""
    joint: int
    """ObjectJointSliding2D carriage-rope."""
    drive: int
    """CoordinateConstraint on the carriage x."""
    park: int
    """CoordinateConstraint on the carriage y, active once the cabin has left."""
    x0: float
    """Start position, m."""
    index: int = 0
    """The cabin's index in ``Scenario.cabins`` (0-based)."""
    spring: int | None = None
    """CoordinateSpringDamper of the suspension (oscillator only)."""


#: The share of a tied "mass" cabin's mass its carriage carries on the cable's centre line: with the
#: 1 g carriage alone between the tie and the rope, Newton failed 0.24 m before the right anchor on the
#: reference (1 ms); 1 % rides the scallop, 1 % of the untied cabin's ripple.
CARRIAGE_SHARE = 0.01
#: The stiffest the "mass" cabin's tie to its carriage gets, N/m: on a hinge the mesh misses no
#: compliance, and 1e9 N/m lets 400 kg sink 4 um.
RIGID_TIE = 1.0e9


def suspension(stiffness: float, compliance: float) -> float:
    """The suspension (N/m; inf: a rigid one, the "mass" cabin's) in series with a point compliance
    of the rope (m/N), N/m, at most RIGID_TIE."""
    return min(1.0 / (1.0 / stiffness + compliance), RIGID_TIE) if compliance > 0 else min(stiffness, RIGID_TIE)


def own_suspension(scenario: Scenario, index: int) -> float:
    """Cabin ``index``'s own suspension, N/m: the oscillator's spring, inf for the "mass" cabin."""
    cabin = scenario.cabins[index]
    return cabin.suspension_stiffness if cabin.load == "oscillator" else math.inf


def suspension_at(scenario: Scenario, kink: KinkCompliance | None, x_ref: float, index: int) -> float:
    """Cabin ``index``'s effective suspension with its carriage on the rope's material point ``x_ref``
    (reference x, m), N/m."""
    k = own_suspension(scenario, index)
    return k if kink is None else suspension(k, kink.at(x_ref))


def on_rope(scenario: Scenario, index: int = 0) -> bool:
    """True when cabin ``index`` is on the rope at the start."""
    cabin = scenario.cabins[index]
    return cabin.load != "none" and cabin.position < scenario.rope.span


def add_cabin(
    mbs,
    scenario: Scenario,
    ground_coordinate,
    rope: RopeItems,
    y0: float,
    index: int = 0,
    kink: KinkCompliance | None = None,
) -> CabinItems:
    """Add carriage, sliding joint, drive and the load model of cabin ``index`` at its position,
    with the rope at height ``y0`` there (``kink``: the suspension in series with it, an oscillator)."""
    cabin, g = scenario.cabins[index], scenario.simulation.gravity
    x0 = float(cabin.position)
    weight = cabin.mass * g
    # with the kink the "mass" cabin hangs from its carriage on the mesh's missing compliance alone
    tied_mass = cabin.load == "mass" and kink is not None
    carriage_mass = scenario.mbs.carriage_mass
    if cabin.load == "mass":
        carriage_mass = CARRIAGE_SHARE * cabin.mass if tied_mass else cabin.mass
    carriage = mbs.AddNode(ei.NodePoint2D(referenceCoordinates=[x0, y0]))
    body = mbs.AddObject(ei.MassPoint2D(nodeNumber=carriage, mass=carriage_mass))
    marker = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=body, localPosition=[0.0, 0.0, 0.0]))
    joint = add_sliding_joint(mbs, marker, rope, x0)
    drive = mbs.AddObject(
        ei.CoordinateConstraint(markerNumbers=[ground_coordinate, coordinate_marker(mbs, carriage, 0)])
    )
    park = mbs.AddObject(
        ei.CoordinateConstraint(
            markerNumbers=[ground_coordinate, coordinate_marker(mbs, carriage, 1)], activeConnector=False
        )
    )
    sprung = spring = None
    if cabin.load == "oscillator" or tied_mass:
        stiffness = suspension_at(scenario, kink, rope.reference_of(x0), index)
        hung = cabin.mass - (carriage_mass if tied_mass else 0.0)
        sprung, spring = _add_sprung_mass(mbs, scenario, carriage, x0, y0, hung, stiffness)
        if tied_mass:
            mbs.AddLoad(ei.LoadForceVector(markerNumber=marker, loadVector=[0.0, -carriage_mass * g, 0.0]))
    else:  # the carriage carries the weight (its own weight would be m g too for "mass")
        mbs.AddLoad(ei.LoadForceVector(markerNumber=marker, loadVector=[0.0, -weight, 0.0]))
    return CabinItems(carriage, sprung, joint, drive, park, x0, index, spring)


def _add_sprung_mass(mbs, scenario: Scenario, carriage, x0: float, y0: float, mass: float, stiffness: float):
    """The oscillator's mass (kg): x tied to the carriage, y on the suspension spring (``stiffness``, N/m);
    returns (node, spring). Its reference equals the carriage's, so the spring's zero rest length is
    offset 0; it starts hanging m g / k below."""
    g = scenario.simulation.gravity
    node = mbs.AddNode(ei.NodePoint2D(referenceCoordinates=[x0, y0], initialCoordinates=[0.0, -mass * g / stiffness]))
    body = mbs.AddObject(ei.MassPoint2D(nodeNumber=node, mass=mass))
    marker = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=body, localPosition=[0.0, 0.0, 0.0]))
    mbs.AddLoad(ei.LoadForceVector(markerNumber=marker, loadVector=[0.0, -mass * g, 0.0]))
    mbs.AddObject(
        ei.CoordinateConstraint(markerNumbers=[coordinate_marker(mbs, carriage, 0), coordinate_marker(mbs, node, 0)])
    )
    spring = mbs.AddObject(
        ei.CoordinateSpringDamper(
            markerNumbers=[coordinate_marker(mbs, carriage, 1), coordinate_marker(mbs, node, 1)],
            stiffness=stiffness,
            damping=0.0,
        )
    )
    return node, spring
