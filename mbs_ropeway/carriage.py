"""The carriage load: the cable-way vehicle (trolley, sprung bearing, swinging
cabin, towing spring) as bodies and joints on the ANCF rope.

x horizontal, y up; theta is the trolley's rotation, which the joints tie to the
rope's slope angle at the trolley; n = (sin theta, -cos theta) is the rope's
normal below it (the cable-way's e_n at alpha = theta).

- trolley m1: ``ObjectRigidBody2D`` held on the cable's centre line by two
  ``ObjectJointSliding2D`` (two-sided: it hangs on the rope), one per wheel,
  ``cabin.trolley_wheelbase`` apart on its x axis: the axis is the wheels'
  chord, so the trolley turns with the rope's tangent and its body -y axis,
  the bearing's guide, is the rope's normal there, turning smoothly over a
  kink (a sheave hinge, the vehicle's own kink). The trolley passes the
  moment of the forces on the guide to the rope as a couple over the wheels.
  Wheelbase 0: one joint at the trolley with ``constrainRotation=True`` (the
  joint's fourth equation r'^T R e_y = 0 keeps the body x axis along the
  cable's slope vector r' at the sliding point); that slope jumps at a sheave
  hinge, and so does the trolley's rotation.
- bearing m2: rigid body in an ``ObjectJointPrismatic2D`` on the trolley (axis
  the trolley's -y, rotation locked to it), sprung by an
  ``ObjectConnectorSpringDamper`` (cf, d) from a point GUIDE_LEVER above the
  trolley on the guide's line, rest length GUIDE_LEVER + r: its force acts
  along the guide and r = 0 is no zero-length spring.
- cabin m3, I3: rigid body (node at its centre of mass) on an
  ``ObjectJointRevolute2D`` at the bearing's node, l above its centre of mass;
  the swing damper Dbeta is an ``ObjectConnectorCoordinateSpringDamper`` on
  the rotations of bearing and cabin (the damper sits in the hinge, so it
  acts on the rate relative to the bearing, which turns with the rope).
- drive point: a mass point whose x is held by a ``CoordinateConstraint``, at
  rest at ``cabin.position`` in the static solve, moved by x_d(t) (step or
  ramp, a user function of t only) in the run; its y is held.
- towing spring: force cs (x_d - x_t) sqrt(1 + (h/L)^2) on the trolley along its
  tangent (the towing rope runs along the track rope; its stretch is measured
  along the chord, as the drive point's travel: cabin.speed is along it). Its horizontal part is a
  ``CoordinateSpringDamper`` on the x of drive and trolley (so cs is in the
  Jacobian and the static problem is regular); the rest, cs (x_d - x_t)
  (cos theta - 1, sin theta), is a ``LoadForceVector`` user function of the
  current state (second order in theta, left out of the Jacobian). The pull
  keeps the tangent's direction, so it is no potential force (its work is
  1.5e-3 of the energy in motion in the energy test).

Trolley and bearing turn only with the rope's slope; their rotary inertia
LOCKED_INERTIA stands for the point masses of the cable-way model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import exudyn as exu
import numpy as np
from exudyn import itemInterface as ei

from mbs_ropeway.rope import RopeItems, add_sliding_joint, coordinate_marker
from ropeway_spec.scenario import Cabin, Scenario

OVT = exu.OutputVariableType
#: Rotary inertia of trolley and bearing, kg m^2: they turn only with the
#: rope's slope (a few hundredths of a radian); small against the cabin's I3.
LOCKED_INERTIA = 1.0e-2
#: Distance from the trolley to the bearing spring's upper end on the guide, m
#: (any value > 0: only the spring's direction depends on it, not its force).
GUIDE_LEVER = 1.0
#: Rotational stiffness holding the cabin at beta = 0 during the static solve
#: only, in units of m3 g l: Exudyn's revolute joint lacks the hinge load's
#: geometric stiffness, so without it the static Jacobian is singular in the
#: cabin angle. The cabin hangs plumb at equilibrium (beta = 0 exactly: only
#: gravity and the hinge act on it), so the spring, relaxed there, moves nothing.
STATIC_SWING_STIFFNESS = 10.0


@dataclass
class CarriageItems:
    """Exudyn indices of the vehicle and its reference (start) configuration."""

    nodes: dict[str, int]
    """NodeRigidBody2D "trolley", "bearing", "cabin"; NodePoint2D "drive"."""
    references: dict[str, np.ndarray]
    """Reference coordinates [x, y, (rotation)] of every node, m and rad."""
    joints: list[int]
    """ObjectJointSliding2D trolley-rope: one per wheel, or one at the trolley
    with its rotation tied to the slope (wheelbase 0)."""
    drive: int
    """CoordinateConstraint on the drive point's x."""
    static_swing: int
    """CoordinateSpringDamper holding the cabin plumb in the static solve."""


@dataclass(frozen=True)
class Disturbance:
    """Offsets from the static equilibrium at the start of a run (tests)."""

    swing: float = 0.0
    """Swing angle beta, rad (the cabin turned about the hinge)."""
    bearing: float = 0.0
    """Bearing deflection u along the rope normal, m (bearing and cabin moved)."""


def tangent_angle(slope: float) -> float:
    """Rotation of a body whose x axis follows a rope of slope ``slope`` (dw/dx), rad."""
    return math.atan(slope)


def normal(theta: np.ndarray | float) -> np.ndarray:
    """Unit normal below a rope at slope angle ``theta`` (rad), shape (..., 2)."""
    return np.stack([np.sin(theta), -np.cos(theta)], axis=-1)


def drive_offset(cabin: Cabin, t: float, stretch: float = 1.0) -> float:
    """Drive point's horizontal travel from its rest position at time t, m ("step": at
    ``speed`` along the chord from t = 0; "ramp": speed rising linearly over ``ramp_time``;
    ``stretch`` is the chord's length per horizontal metre)."""
    if t <= 0.0:
        return 0.0
    if cabin.drive == "ramp" and t < cabin.ramp_time:
        return 0.5 * cabin.speed * t * t / cabin.ramp_time / stretch
    return cabin.speed * (t - 0.5 * cabin.ramp_time if cabin.drive == "ramp" else t) / stretch


def add_carriage(
    mbs, scenario: Scenario, ground_coordinate, rope: RopeItems, y0: float, slope0: float
) -> CarriageItems:
    """Add the vehicle with its trolley on the rope at (cabin.position, ``y0``),
    where the rope's slope is ``slope0``; set up for the static solve."""
    cabin, g = scenario.cabin, scenario.simulation.gravity
    theta = tangent_angle(slope0)
    trolley_at = np.array([cabin.position, y0])
    hinge_at = trolley_at + (
        cabin.bearing_offset + (cabin.bearing_mass + cabin.mass) * g / cabin.bearing_stiffness
    ) * normal(theta)
    refs = {
        "trolley": np.array([*trolley_at, theta]),
        "bearing": np.array([*hinge_at, theta]),
        "cabin": np.array([hinge_at[0], hinge_at[1] - cabin.hanger_length, 0.0]),
        "drive": trolley_at.copy(),
    }
    nodes, bodies = {}, {}
    for name, mass, inertia in (
        ("trolley", cabin.trolley_mass, LOCKED_INERTIA),
        ("bearing", cabin.bearing_mass, LOCKED_INERTIA),
        ("cabin", cabin.mass, cabin.cabin_inertia),
    ):
        nodes[name] = mbs.AddNode(ei.NodeRigidBody2D(referenceCoordinates=refs[name].tolist()))
        bodies[name] = mbs.AddObject(ei.ObjectRigidBody2D(nodeNumber=nodes[name], mass=mass, inertia=inertia))
        mbs.AddLoad(ei.LoadForceVector(markerNumber=_marker(mbs, bodies[name]), loadVector=[0.0, -mass * g, 0.0]))
    trolley, bearing = _marker(mbs, bodies["trolley"]), _marker(mbs, bodies["bearing"])
    joints = _add_wheels(mbs, bodies["trolley"], trolley, rope, refs["trolley"], scenario.cabin.trolley_wheelbase)
    _add_bearing(mbs, cabin, bodies, trolley, bearing)
    static_swing = _add_swing(mbs, scenario, ground_coordinate, nodes, bodies, bearing)
    nodes["drive"], drive = _add_drive(mbs, ground_coordinate, refs["drive"])
    _add_towing(mbs, cabin.towing_stiffness * scenario.rope.chord_factor, nodes, refs, trolley)
    return CarriageItems(nodes, refs, joints, drive, static_swing)


def _marker(mbs, body, local: tuple[float, float] = (0.0, 0.0)):
    return mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=body, localPosition=[local[0], local[1], 0.0]))


def _add_wheels(mbs, body, centre, rope: RopeItems, start: np.ndarray, wheelbase: float) -> list[int]:
    """The trolley's hold on the rope: a sliding joint per wheel, the wheels
    ``wheelbase`` apart on the trolley's x axis (it turns with their chord),
    or for wheelbase 0 one joint at ``centre`` that ties the trolley's
    rotation to the cable's slope there. ``start`` is [x, y, rotation]."""
    if wheelbase <= 0.0:
        return [add_sliding_joint(mbs, centre, rope, float(start[0]), rotate=True)]
    half = 0.5 * wheelbase
    return [
        add_sliding_joint(
            mbs, _marker(mbs, body, (side * half, 0.0)), rope, float(start[0] + side * half * math.cos(start[2]))
        )
        for side in (-1.0, 1.0)
    ]


def _add_bearing(mbs, cabin: Cabin, bodies: dict, trolley, bearing) -> None:
    """Guide (prismatic joint along the trolley's -y) and the bearing spring-damper along it."""
    mbs.AddObject(
        ei.ObjectJointPrismatic2D(
            markerNumbers=[trolley, bearing], axisMarker0=[0.0, -1.0, 0.0], normalMarker1=[1.0, 0.0, 0.0]
        )
    )
    lever = _marker(mbs, bodies["trolley"], (0.0, GUIDE_LEVER))
    mbs.AddObject(
        ei.ObjectConnectorSpringDamper(
            markerNumbers=[lever, bearing],
            referenceLength=GUIDE_LEVER + cabin.bearing_offset,
            stiffness=cabin.bearing_stiffness,
            damping=cabin.bearing_damping,
        )
    )


def _add_swing(mbs, scenario: Scenario, ground_coordinate, nodes: dict, bodies: dict, bearing):
    """Hinge bearing-cabin, the swing damper on the relative rotation, and the
    static-only spring on the cabin's rotation; returns the latter."""
    cabin = scenario.cabin
    mbs.AddObject(
        ei.ObjectJointRevolute2D(markerNumbers=[bearing, _marker(mbs, bodies["cabin"], (0.0, cabin.hanger_length))])
    )
    rotation = coordinate_marker(mbs, nodes["cabin"], 2)
    mbs.AddObject(
        ei.CoordinateSpringDamper(
            markerNumbers=[coordinate_marker(mbs, nodes["bearing"], 2), rotation],
            stiffness=0.0,
            damping=cabin.swing_damping,
        )
    )
    stiffness = STATIC_SWING_STIFFNESS * cabin.mass * scenario.simulation.gravity * cabin.hanger_length
    return mbs.AddObject(ei.CoordinateSpringDamper(markerNumbers=[ground_coordinate, rotation], stiffness=stiffness))


def _add_drive(mbs, ground_coordinate, position: np.ndarray):
    """The drive point: x held by a constraint (returned), y fixed."""
    node = mbs.AddNode(ei.NodePoint2D(referenceCoordinates=position.tolist()))
    mbs.AddObject(ei.MassPoint2D(nodeNumber=node, mass=1.0))
    drive = mbs.AddObject(ei.CoordinateConstraint(markerNumbers=[ground_coordinate, coordinate_marker(mbs, node, 0)]))
    mbs.AddObject(ei.CoordinateConstraint(markerNumbers=[ground_coordinate, coordinate_marker(mbs, node, 1)]))
    return node, drive


def _add_towing(mbs, cs: float, nodes: dict, refs: dict, trolley) -> None:
    """Towing spring along the trolley's tangent, force ``cs`` (x_d - x_t) (N/m: the
    cable way's cs times the chord's length per horizontal metre, so that its
    stretch is measured along the rope): horizontal part as a coordinate
    spring, the tilt's share as a state-dependent load."""
    mbs.AddObject(
        ei.CoordinateSpringDamper(
            markerNumbers=[coordinate_marker(mbs, nodes["trolley"], 0), coordinate_marker(mbs, nodes["drive"], 0)],
            stiffness=cs,
        )
    )
    trolley_node, drive_node = nodes["trolley"], nodes["drive"]
    x_gap, theta_ref = float(refs["drive"][0] - refs["trolley"][0]), float(refs["trolley"][2])

    def load(mbs, t, vector):
        q = mbs.GetNodeOutput(trolley_node, OVT.Coordinates)
        return tilt_share(cs * (x_gap + mbs.GetNodeOutput(drive_node, OVT.Coordinates)[0] - q[0]), theta_ref + q[2])

    mbs.AddLoad(ei.LoadForceVector(markerNumber=trolley, loadVector=[0.0, 0.0, 0.0], loadVectorUserFunction=load))


def tilt_share(force: float, theta: float) -> list[float]:
    """The towing force ``force`` (N) along a tangent at ``theta`` (rad) less its
    horizontal coordinate spring's part: [x, y, z] of the rest, N. It makes the
    towing spring non-conservative at second order in theta (the pull keeps
    the tangent's direction, its magnitude measures x)."""
    return [force * (math.cos(theta) - 1.0), force * math.sin(theta), 0.0]


def add_sensors(mbs, items: CarriageItems) -> dict:
    """In-memory sensors: every node's coordinates, the cabin's accelerations, the joint force."""

    def node(n, what):
        return mbs.AddSensor(ei.SensorNode(nodeNumber=n, outputVariableType=what, storeInternal=True))

    sensors = {name: node(n, OVT.Coordinates) for name, n in items.nodes.items()}
    sensors["cabin_tt"] = node(items.nodes["cabin"], OVT.Coordinates_tt)
    sensors["joints"] = [
        mbs.AddSensor(ei.SensorObject(objectNumber=j, outputVariableType=OVT.Force, storeInternal=True))
        for j in items.joints
    ]
    return sensors


def start_motion(mbs, scenario: Scenario, items: CarriageItems, disturbance: Disturbance | None = None) -> None:
    """From the static state (already the initial state): the static swing
    spring off, the drive switched to x_d(t), the optional disturbance applied."""
    cabin = scenario.cabin
    mbs.SetObjectParameter(items.static_swing, "stiffness", 0.0)
    stretch = scenario.rope.chord_factor
    mbs.SetObjectParameter(
        items.drive, "offsetUserFunction", lambda mbs, t, item, offset: drive_offset(cabin, t, stretch)
    )
    if disturbance is not None:
        _disturb(mbs, scenario, items, disturbance)


def _disturb(mbs, scenario: Scenario, items: CarriageItems, disturbance: Disturbance) -> None:
    """Move bearing and cabin by the disturbance in the initial state (at rest)."""
    data = mbs.systemData
    q = np.array(data.GetODE2Coordinates(exu.ConfigurationType.Initial))

    def at(name):
        first = mbs.GetNodeODE2Index(items.nodes[name])
        return slice(first, first + 3)

    theta = items.references["trolley"][2] + q[at("trolley")][2]
    shift = disturbance.bearing * normal(theta)
    beta = disturbance.swing
    rotation = items.references["cabin"][2] + q[at("cabin")][2]
    assert abs(rotation) < 1e-9, "the cabin hangs plumb at the static equilibrium"
    swing = scenario.cabin.hanger_length * np.array([-math.sin(beta), 1.0 - math.cos(beta)])
    q[at("bearing")] += [*shift, 0.0]
    q[at("cabin")] += [*(shift + swing), -beta]
    data.SetODE2Coordinates(q, exu.ConfigurationType.Initial)


def static_state(mbs, items: CarriageItems) -> tuple[float, float]:
    """Trolley x (m) and its force on the rope (N, down +, dynamic-solver sign) now."""
    x = float(items.references["trolley"][0] + mbs.GetNodeOutput(items.nodes["trolley"], OVT.Coordinates)[0])
    return x, sum(float(np.asarray(mbs.GetObjectOutput(j, OVT.Force))[1]) for j in items.joints)


def signals(scenario: Scenario, items: CarriageItems, data: dict) -> tuple[dict, dict]:
    """The cabin signals of DynamicResult and the CARRIAGE_SIGNALS (extra) from
    the vehicle's sensor rows on the output grid."""
    cabin, refs, stretch = scenario.cabin, items.references, scenario.rope.chord_factor
    trolley = refs["trolley"] + data["trolley"]
    bearing = refs["bearing"] + data["bearing"]
    cabin_q = refs["cabin"] + data["cabin"]
    drive_x = refs["drive"][0] + data["drive"][:, 0]
    deflection = np.sum((bearing[:, :2] - trolley[:, :2]) * normal(trolley[:, 2]), axis=1) - cabin.bearing_offset
    force = sum(np.asarray(joint)[:, 1] for joint in data["joints"])
    standard = {
        "cabin_x": trolley[:, 0],
        "cabin_y": trolley[:, 1],
        "rope_w_at_cabin": trolley[:, 1],
        "cabin_force": force,
    }
    extra = {
        "cabin_swing_angle": 0.0 - cabin_q[:, 2],  # 0.0 -: no "-0" in the files
        "cabin_bearing_deflection": deflection,
        "cabin_excursion": (trolley[:, 0] - drive_x) * stretch,  # along the rope
        "cabin_acceleration_x": data["cabin_tt"][:, 0],
        "cabin_acceleration_y": data["cabin_tt"][:, 1],
        "towing_force": cabin.towing_stiffness * stretch * (drive_x - trolley[:, 0]),
    }
    return standard, extra


def energy(scenario: Scenario, items: CarriageItems, mbs) -> float:
    """The vehicle's energy now with the drive at rest, J: kinetic, gravity,
    bearing, towing spring (the rope's is not included)."""
    cabin, g = scenario.cabin, scenario.simulation.gravity
    q = {k: items.references[k] + np.asarray(mbs.GetNodeOutput(n, OVT.Coordinates)) for k, n in items.nodes.items()}
    v = {k: np.asarray(mbs.GetNodeOutput(n, OVT.Coordinates_t)) for k, n in items.nodes.items()}
    total = 0.0
    for name, mass, inertia in (
        ("trolley", cabin.trolley_mass, LOCKED_INERTIA),
        ("bearing", cabin.bearing_mass, LOCKED_INERTIA),
        ("cabin", cabin.mass, cabin.cabin_inertia),
    ):
        total += 0.5 * mass * float(v[name][:2] @ v[name][:2]) + 0.5 * inertia * float(v[name][2]) ** 2
        total += mass * g * float(q[name][1])
    u = float((q["bearing"][:2] - q["trolley"][:2]) @ normal(q["trolley"][2])) - cabin.bearing_offset
    total += 0.5 * cabin.bearing_stiffness * u**2
    stretch = scenario.rope.chord_factor
    return total + 0.5 * cabin.towing_stiffness * (stretch * float(q["drive"][0] - q["trolley"][0])) ** 2
