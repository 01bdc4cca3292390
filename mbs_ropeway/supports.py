"""The tower: sheaves as rigid circles in penalty contact with the cable.

Each sheave gets one ObjectContactFrictionCircleCable2D (frictionless) per
cable element near it. The rope kinks over a sheave at a mesh node (see
geometry.mesh), which is a vertex shared by the last segment of one element
and the first of the next: both see the same penetration, so Exudyn's
per-segment stiffness acts twice. CONTACT_SHARE halves it so the effective
point stiffness equals support.contact_stiffness (measured in
tests/mbs_ropeway/test_static.py). With mbs.rim_factor > 0 the contacts are
that many times stiffer and touch a light rim on a spring of the lining's
stiffness to the axle (_add_rim; tests/mbs_ropeway/test_rim.py).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from exudyn import itemInterface as ei

from mbs_ropeway import battery, geometry, shape
from mbs_ropeway.rope import RopeItems, coordinate_marker
from mbs_ropeway.settings import RIM_MASS, RIMS_MASSLESS, MbsSettings
from ropeway_spec.battery import beam_level
from ropeway_spec.scenario import Scenario, Support

#: Segments of the cable that carry one point contact at a mesh node.
CONTACT_SHARE = 2.0
#: Gap written for a segment that is clear of the sheave (Exudyn's convention).
CLEAR_GAP = 0.1


@dataclass
class SupportItems:
    """Exudyn indices of the tower."""

    kind: str
    """support.type."""
    centre_markers: list = field(default_factory=list)
    """Rigid-body marker at each sheave centre."""
    contacts: list = field(default_factory=list)
    """Per sheave: list of (contact object, data node, element index)."""
    body_nodes: list = field(default_factory=list)
    """Rocker: [rigid-body node]; battery: one per beam, in beam order; sprung: one node per sheave."""
    joint: int | None = None
    """Rocker and battery: revolute joint of the (top) beam to ground."""
    lock: int | None = None
    """Rocker: constraint on its angle, inactive except in the stability check."""
    locks: list = field(default_factory=list)
    """Battery: one such constraint per beam."""
    hinges: list = field(default_factory=list)
    """Per sheave: the reference x of the rope's material on its contact point at the start (its hinge), m."""


def add_supports(
    mbs,
    scenario: Scenario,
    ground,
    ground_coordinate,
    rope: RopeItems,
    start_nodes: tuple[np.ndarray, np.ndarray],
    hinges: np.ndarray,
    centres: list[np.ndarray] | None = None,
) -> list[SupportItems]:
    """Add every tower (left to right) with its sheaves and their contacts; ``start_nodes`` is the
    rope's start state (rope.element_ends), ``hinges`` the reference x of every sheave's hinge (m,
    left to right), ``centres`` every tower's sheave centres in that state (m; None: unloaded at the
    start angle)."""
    items, first = [], 0
    for k, support in enumerate(scenario.towers):
        own = [float(h) for h in hinges[first : first + support.sheave_count]]
        at = None if centres is None else centres[k]
        items.append(add_support(mbs, scenario, support, ground, ground_coordinate, rope, start_nodes, own, at))
        first += support.sheave_count
    return items


def add_support(
    mbs,
    scenario: Scenario,
    support: Support,
    ground,
    ground_coordinate,
    rope: RopeItems,
    start_nodes: tuple[np.ndarray, np.ndarray],
    hinges: list[float],
    start_centres: np.ndarray | None = None,
) -> SupportItems:
    """Add one tower's sheaves (fixed, sprung, rocker or battery) and their contacts at the ``hinges``
    (reference x, m, one per sheave), their start gaps to ``start_centres`` (m; None: the unloaded
    centres at the start angle)."""
    items = SupportItems(support.type)
    if support.type == "none":
        return items
    angle = geometry.start_angle(scenario, support)
    centres = geometry.sheave_centres(support, angle)
    bodies = _without_rims(support, scenario.mbs)
    if support.type == "fixed":
        items.centre_markers = [
            mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=ground, localPosition=[*c, 0.0])) for c in centres
        ]
    elif support.type == "sprung":
        _add_sprung(mbs, bodies, ground_coordinate, centres, items)
    elif support.type == "battery":
        _add_battery(mbs, bodies, scenario.simulation.gravity, ground, ground_coordinate, items, angle)
    else:
        _add_rocker(mbs, bodies, scenario.simulation.gravity, ground, ground_coordinate, items, angle)
    gaps_to = centres if start_centres is None else start_centres
    for marker, centre, hinge in zip(items.centre_markers, gaps_to, hinges):
        if scenario.mbs.rim_factor > 0:
            marker = _add_rim(
                mbs, support, scenario.mbs, scenario.simulation.gravity, ground_coordinate, marker, centre
            )
        items.contacts.append(_add_contacts(mbs, scenario, support, marker, centre, rope, hinge, start_nodes))
    items.hinges = hinges
    return items


def _without_rims(support: Support, settings: MbsSettings) -> Support:
    """The support whose bodies carry its sheaves: with rims each sheave's mass less its rim's (RIM_MASS)."""
    if settings.rim_factor > 0 and support.type not in RIMS_MASSLESS:
        return dataclasses.replace(support, sheave_mass=support.sheave_mass - RIM_MASS)
    return support


def _add_rim(
    mbs, support: Support, settings: MbsSettings, g: float, ground_coordinate, axle_marker, centre: np.ndarray
):
    """A light rim (RIM_MASS) at the sheave's centre ``centre`` (m) on an isotropic spring-damper to its
    axle (support.contact_damping; the stiffness below), for mbs.rim_factor > 0; returns its rigid marker."""
    node = mbs.AddNode(ei.NodeRigidBody2D(referenceCoordinates=[float(centre[0]), float(centre[1]), 0.0]))
    inertia = 0.5 * RIM_MASS * support.sheave_radius**2
    body = mbs.AddObject(ei.ObjectRigidBody2D(nodeNumber=node, mass=RIM_MASS, inertia=inertia))
    rim = mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=body, localPosition=[0.0, 0.0, 0.0]))
    # its turn is held: a frictionless contact puts no moment on it
    mbs.AddObject(ei.CoordinateConstraint(markerNumbers=[ground_coordinate, coordinate_marker(mbs, node, 2)]))
    # in series with the stiff contact of two touching segments (the kink on its hinge node) the spring
    # gives exactly the lining's stiffness, and the dashpot its damping at frequencies well below the
    # lining's k / c (the dashpot sees the rim's share (f - 1) / f of the penetration); one segment
    # touching: 1 / (1 + 1 / mbs.rim_factor) of the stiffness
    share = settings.rim_factor / (settings.rim_factor - 1.0)
    k, c = support.contact_stiffness * share, support.contact_damping * share**2
    mbs.AddObject(
        ei.CartesianSpringDamper(markerNumbers=[axle_marker, rim], stiffness=[k, k, 0.0], damping=[c, c, 0.0])
    )
    if support.turns:  # where the sheaves weigh (a sprung one's weight is its preload)
        mbs.AddLoad(ei.LoadForceVector(markerNumber=rim, loadVector=[0.0, -RIM_MASS * g, 0.0]))
    return rim


def _add_sprung(mbs, support, ground_coordinate, centres: np.ndarray, items: SupportItems) -> None:
    """Each sheave a rigid disc on a vertical spring; x and rotation held. The
    spring's preload carries the sheave's own weight, so neither appears and
    the unloaded top stays at sheave_top."""
    for centre in centres:
        node = mbs.AddNode(ei.NodeRigidBody2D(referenceCoordinates=[*centre, 0.0]))
        inertia = 0.5 * support.sheave_mass * support.sheave_radius**2
        body = mbs.AddObject(ei.ObjectRigidBody2D(nodeNumber=node, mass=support.sheave_mass, inertia=inertia))
        for coordinate in (0, 2):
            mbs.AddObject(
                ei.CoordinateConstraint(markerNumbers=[ground_coordinate, coordinate_marker(mbs, node, coordinate)])
            )
        mbs.AddObject(
            ei.CoordinateSpringDamper(
                markerNumbers=[ground_coordinate, coordinate_marker(mbs, node, 1)],
                stiffness=float(support.spring_stiffness),
                damping=0.0,
            )
        )
        items.body_nodes.append(node)
        items.centre_markers.append(mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=body, localPosition=[0.0, 0.0, 0.0])))


def _add_rocker(
    mbs, support: Support, g: float, ground, ground_coordinate, items: SupportItems, angle: float = 0.0
) -> None:
    """One rigid body (body and both sheaves) with its node at the combined
    centre of mass (0, d) of the rocker frame, pinned at the pivot (g: gravity, m/s^2), starting
    turned by ``angle`` (rad; its reference configuration stays level, so its coordinate is the angle)."""
    pivot, d, a = np.asarray(support.pivot, dtype=float), support.axle_height, support.half_spacing
    assert d is not None and a is not None, "a rocker has an axle height and a half spacing"
    mass = support.body_mass + 2 * support.sheave_mass
    inertia_com = support.body_inertia + 2 * support.sheave_mass * a**2
    node = mbs.AddNode(
        ei.NodeRigidBody2D(referenceCoordinates=[pivot[0], pivot[1] + d, 0.0], initialCoordinates=_turned(angle, d))
    )
    body = mbs.AddObject(ei.ObjectRigidBody2D(nodeNumber=node, mass=mass, inertia=inertia_com))
    pin_ground = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=ground, localPosition=[*pivot, 0.0]))
    pin_body = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=body, localPosition=[0.0, -d, 0.0]))
    items.joint = mbs.AddObject(ei.ObjectJointRevolute2D(markerNumbers=[pin_ground, pin_body]))
    centre_marker = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=body, localPosition=[0.0, 0.0, 0.0]))
    mbs.AddLoad(ei.LoadForceVector(markerNumber=centre_marker, loadVector=[0.0, -mass * g, 0.0]))
    if support.pivot_damping > 0:  # rotational damper at the pivot: moment -c phi' on the rocker
        mbs.AddObject(
            ei.CoordinateSpringDamper(
                markerNumbers=[ground_coordinate, coordinate_marker(mbs, node, 2)],
                stiffness=0.0,
                damping=support.pivot_damping,
            )
        )
    items.lock = mbs.AddObject(
        ei.CoordinateConstraint(
            markerNumbers=[ground_coordinate, coordinate_marker(mbs, node, 2)], activeConnector=False
        )
    )
    items.body_nodes.append(node)
    items.centre_markers = [
        mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=body, localPosition=[x, 0.0, 0.0])) for x in (-a, a)
    ]


def _turned(angle: float, d: float, moved: np.ndarray | None = None) -> list[float]:
    """Initial coordinates (displacements from the level reference) of a body node at (0, d) in its
    frame, m, m, rad, once the frame has turned by ``angle`` about its pivot and the pivot has moved
    by ``moved`` (m)."""
    dx, dy = (0.0, 0.0) if moved is None else (float(moved[0]), float(moved[1]))
    return [dx - d * math.sin(angle), dy + d * (math.cos(angle) - 1.0), angle]


def _add_battery(
    mbs, support: Support, g: float, ground, ground_coordinate, items: SupportItems, angle: float = 0.0
) -> None:
    """One rigid body per beam (node at its centre of mass (0, d) of its frame), each on a
    revolute joint at its pivot: the top beam to ground, the others to their parent's end.
    The leaf beams carry their two rollers as point masses at their ends (as the rocker).
    Every beam starts turned by ``angle`` (rad; the reference configuration stays level)."""
    a, d = battery.beam_geometry(support)
    at = battery.pivots(support, np.zeros(len(a)))
    turned_at = battery.pivots(support, np.full(len(a), angle))
    leaves = set(battery.leaves(support))
    bodies: list[int] = []
    for b, level in enumerate(support.level[beam_level(j)] for j in range(len(a))):
        rollers = 2 * support.sheave_mass if b in leaves else 0.0
        assert level.mass is not None and level.inertia is not None, "a valid level has its mass and inertia"
        mass, inertia = level.mass + rollers, level.inertia + rollers * a[b] ** 2
        moved = turned_at[b] - at[b]  # the pivot's displacement from the level reference
        node = mbs.AddNode(
            ei.NodeRigidBody2D(
                referenceCoordinates=[at[b][0], at[b][1] + d[b], 0.0],
                initialCoordinates=_turned(angle, d[b], moved),
            )
        )
        body = mbs.AddObject(ei.ObjectRigidBody2D(nodeNumber=node, mass=mass, inertia=inertia))
        pin_body = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=body, localPosition=[0.0, -d[b], 0.0]))
        if b == 0:
            pin = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=ground, localPosition=[*at[0], 0.0]))
        else:
            parent, side = (b - 1) // 2, -1.0 if b % 2 == 1 else 1.0
            pin = mbs.AddMarker(
                ei.MarkerBodyPosition(bodyNumber=bodies[parent], localPosition=[side * a[parent], 0.0, 0.0])
            )
        joint = mbs.AddObject(ei.ObjectJointRevolute2D(markerNumbers=[pin, pin_body]))
        items.joint = joint if b == 0 else items.joint
        centre = mbs.AddMarker(ei.MarkerBodyPosition(bodyNumber=body, localPosition=[0.0, 0.0, 0.0]))
        mbs.AddLoad(ei.LoadForceVector(markerNumber=centre, loadVector=[0.0, -mass * g, 0.0]))
        turn = coordinate_marker(mbs, node, 2)
        reference = ground_coordinate if b == 0 else coordinate_marker(mbs, items.body_nodes[(b - 1) // 2], 2)
        if level.pivot_damping > 0:  # moment -c (rate relative to the parent) at the pivot
            mbs.AddObject(
                ei.CoordinateSpringDamper(markerNumbers=[reference, turn], stiffness=0.0, damping=level.pivot_damping)
            )
        items.locks.append(
            mbs.AddObject(ei.CoordinateConstraint(markerNumbers=[ground_coordinate, turn], activeConnector=False))
        )
        bodies.append(body)
        items.body_nodes.append(node)
        if b in leaves:
            items.centre_markers += [
                mbs.AddMarker(ei.MarkerBodyRigid(bodyNumber=body, localPosition=[x, 0.0, 0.0])) for x in (-a[b], a[b])
            ]


def _add_contacts(
    mbs,
    scenario: Scenario,
    support: Support,
    centre_marker,
    centre: np.ndarray,
    rope: RopeItems,
    hinge: float,
    start_nodes: tuple[np.ndarray, np.ndarray],
) -> list:
    """Contacts of one sheave with every element whose midpoint is within
    mbs.contact_range of the hinge (its reference x, m), and always the two that meet
    there. Each data node starts with the
    real gaps of the start shape: a segment marked clear while it overlaps
    would let Newton pull the rope through the sheave."""
    settings = scenario.mbs
    n = settings.contact_segments
    midpoints = 0.5 * (rope.x_ref[:-1] + rope.x_ref[1:])
    contacts = []
    touching = (rope.x_ref[:-1] <= hinge + 1e-9) & (rope.x_ref[1:] >= hinge - 1e-9)
    for i in np.flatnonzero(touching | (np.abs(midpoints - hinge) <= settings.contact_range)):
        shape_marker = mbs.AddMarker(ei.MarkerBodyCable2DShape(bodyNumber=rope.elements[i], numberOfSegments=n))
        gaps = segment_gaps(start_nodes, rope, int(i), centre, support.sheave_radius, n)
        gaps = np.where(gaps < 0, gaps, CLEAR_GAP).tolist()
        data = mbs.AddNode(
            ei.NodeGenericData(initialCoordinates=gaps + [-2.0] * n + [0.0] * n, numberOfDataCoordinates=3 * n)
        )
        contact = mbs.AddObject(
            ei.ObjectContactFrictionCircleCable2D(
                markerNumbers=[centre_marker, shape_marker],
                nodeNumber=data,
                numberOfContactSegments=n,
                contactStiffness=support.contact_stiffness / CONTACT_SHARE,  # rims: stiffened by the static solve
                contactDamping=0.0 if settings.rim_factor > 0 else support.contact_damping / CONTACT_SHARE,
                frictionCoefficient=0.0,
                circleRadius=support.sheave_radius,
                useSegmentNormals=True,
            )
        )
        contacts.append((contact, data, int(i)))
    return contacts


def _contacts(scenario: Scenario, towers: list[SupportItems]):
    """Every contact object with its support, tower by tower."""
    for support, items in zip(scenario.towers, towers):
        for contacts in items.contacts:
            for contact, _, _ in contacts:
                yield support, contact


def stiffen_rims(mbs, scenario: Scenario, towers: list[SupportItems], factor: float) -> None:
    """Set every contact's stiffness to ``factor`` times its lining's (mbs.rim_factor > 0: the static
    solve's continuation from the soft contact, 1, as built, to the rims' mbs.rim_factor)."""
    for support, contact in _contacts(scenario, towers):
        mbs.SetObjectParameter(contact, "contactStiffness", support.contact_stiffness * factor / CONTACT_SHARE)


def rim_stiffness(mbs, scenario: Scenario, towers: list[SupportItems]) -> float:
    """The contacts' stiffness now over their linings' (stiffen_rims' factor; 1 without contacts)."""
    for support, contact in _contacts(scenario, towers):
        return float(mbs.GetObjectParameter(contact, "contactStiffness")) * CONTACT_SHARE / support.contact_stiffness
    return 1.0


def segment_gaps(
    nodes: tuple[np.ndarray, np.ndarray],
    rope: RopeItems,
    element: int,
    centre: np.ndarray,
    radius: float,
    segments: int,
) -> np.ndarray:
    """Gap (distance minus radius) of each straight contact segment of one
    element to a sheave circle, m; negative means penetration."""
    lam = np.linspace(0.0, 1.0, segments + 1)
    pts = shape.positions(nodes, rope.lengths, np.full(segments + 1, element), lam)
    p0, p1 = pts[:-1], pts[1:]
    vs, vp = p1 - p0, centre - p0
    rho = np.clip(np.sum(vs * vp, axis=1) / np.sum(vs * vs, axis=1), 0.0, 1.0)
    closest = p0 + rho[:, None] * vs
    return np.linalg.norm(centre - closest, axis=1) - radius
