"""The rope: ANCF cable elements between the anchors, gravity, damping.

The reference line is the chord from (0, 0) to (L, h) (rope.right_height h):
node reference coordinates [x, (h/L) x, cos a, sin a] with a the chord's
angle, element lengths the chord's, node displacements measured from it.
Mass, weight and damping per metre of rope act on the chord's length, so per
horizontal metre they are sqrt(1 + (h/L)^2) times the level values, as in
the Galerkin model. ``add_sliding_joint`` puts a body on the rope (the
cabin's carriage, the trolley's wheels).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import exudyn as exu
import numpy as np
from exudyn import itemInterface as ei

from ropeway_spec.scenario import Scenario


@dataclass
class RopeItems:
    """Exudyn indices of the rope and the reference mesh."""

    x_ref: np.ndarray
    """Reference x of the mesh points, m."""
    lengths: np.ndarray
    """Reference element lengths (along the chord), m."""
    nodes: list
    """NodePoint2DSlope1 indices (a hinged mesh point has two)."""
    element_nodes: np.ndarray
    """Positions in ``nodes`` of each element's first and second node, shape (elements, 2)."""
    elements: list
    """ObjectANCFCable2D indices."""
    anchor_constraints: dict
    """CoordinateConstraint per anchor coordinate: "left_x", "left_y", "right_y"
    and "right_x" (fixed anchor only)."""
    prestrain: float
    """Reference axial strain now set on every element."""
    chord_slope: float = 0.0
    """h / L of the reference line, 1."""
    start_x: np.ndarray | None = None
    """x of the mesh points in the start state, m (geometry.start_shape; None: at x_ref)."""

    def reference_of(self, x: float) -> float:
        """Reference x of the rope's material at span point x in the start state, m."""
        return float(x) if self.start_x is None else float(np.interp(x, self.start_x, self.x_ref))


def add_rope(
    mbs,
    scenario: Scenario,
    ground_coordinate,
    x_ref: np.ndarray,
    start: np.ndarray,
    hinges: set[int] | frozenset[int] = frozenset(),
) -> RopeItems:
    """Add nodes, elements, anchors, and gravity and damping (one object).

    At a mesh point in ``hinges`` the rope gets two nodes with equal
    positions and free slopes: a C1 cable element cannot kink at a node, and
    the rope's kink over a sheave (bending length sqrt(EI/S), about 2 cm)
    would otherwise be smeared over the neighbouring elements.

    The reference strain -S sqrt(1 + (h/L)^2)/EA makes the straight rope carry
    the horizontal tension S at its reference length, so the counterweight end
    stays near x = L; with a fixed anchor the static solve corrects it (see
    mbs_ropeway.static). ``start`` is the absolute start state [x, y, x', y'] of every mesh point
    (m and the slope per reference arc length along the chord, shape (points, 4); both copies of a
    hinge alike).
    """
    rope, settings = scenario.rope, scenario.mbs
    chord, factor = rope.chord_slope, rope.chord_factor
    lengths = np.diff(x_ref) * factor
    prestrain = -rope.tension * factor / rope.axial_stiffness
    nodes, element_nodes = [], np.zeros((len(lengths), 2), dtype=int)
    reference = _reference(x_ref, chord)
    for i, (ref, state) in enumerate(zip(reference, start)):
        copies = 2 if i in hinges else 1
        for _ in range(copies):
            nodes.append(
                mbs.AddNode(
                    ei.NodePoint2DSlope1(
                        # the slope is d/ds along the chord: its reference cos a (1, h/L)
                        referenceCoordinates=ref.tolist(),
                        initialCoordinates=(state - ref).tolist(),
                    )
                )
            )
        if copies == 2:
            for coordinate in (0, 1):
                mbs.AddObject(
                    ei.CoordinateConstraint(
                        markerNumbers=[
                            coordinate_marker(mbs, nodes[-2], coordinate),
                            coordinate_marker(mbs, nodes[-1], coordinate),
                        ]
                    )
                )
        if i < len(lengths):
            element_nodes[i, 0] = len(nodes) - 1
        if i > 0:
            element_nodes[i - 1, 1] = len(nodes) - copies
    elements = []
    for i, ell in enumerate(lengths):
        first, second = element_nodes[i]
        element = mbs.AddObject(
            ei.ObjectANCFCable2D(
                nodeNumbers=[nodes[first], nodes[second]],
                length=float(ell),
                massPerLength=rope.mass_per_length,
                axialStiffness=rope.axial_stiffness,
                bendingStiffness=rope.bending_stiffness,
                referenceAxialStrain=prestrain,
                useReducedOrderIntegration=int(settings.reduced_integration),
            )
        )
        elements.append(element)
    weight = rope.mass_per_length * scenario.simulation.gravity
    if settings.distributed_forces == "per_element":
        _add_per_element_forces(
            mbs, ground_coordinate, nodes, elements, element_nodes, lengths, scenario.simulation.gravity, rope.damping
        )
    else:
        add_distributed_forces(mbs, nodes, element_nodes, lengths, weight, rope.damping)
    anchors = _add_anchors(mbs, scenario, ground_coordinate, nodes)
    return RopeItems(x_ref, lengths, nodes, element_nodes, elements, anchors, prestrain, chord, start[:, 0].copy())


def coordinate_marker(mbs, node, coordinate: int):
    """A marker on one coordinate of a node."""
    return mbs.AddMarker(ei.MarkerNodeCoordinate(nodeNumber=node, coordinate=coordinate))


def add_distributed_forces(
    mbs, nodes: list, element_nodes: np.ndarray, lengths: np.ndarray, weight: float, damping: float
) -> int:
    """Self-weight and damping of the whole rope as one ObjectGenericODE2 over
    all rope nodes; returns its index.

    Its force vector is the consistent gravity load of each cubic element,
    weight [N/m] times (l/2, l^2/12, l/2, -l^2/12) on (y, y', y, y') of its two
    nodes (what Exudyn's mass-proportional load integrates); its damping
    matrix is the distributed damping c [N s/m^2] lumped to the vertical
    coordinate of each node, c times the node's tributary length. One object
    costs a small fraction of one load per element and one damper per node
    (the two were 45 % of a residual evaluation on the reference scenario).
    Its Jacobian is the damping matrix only (a user function returning no
    further terms; without it Exudyn differentiates all coordinates numerically).
    """
    size = 4 * len(nodes)
    force = np.zeros(size)
    tributary = np.zeros(len(nodes))
    for (first, second), ell in zip(element_nodes, lengths):
        force[[4 * first + 1, 4 * second + 1]] -= 0.5 * weight * ell
        force[4 * first + 3] -= weight * ell**2 / 12.0
        force[4 * second + 3] += weight * ell**2 / 12.0
        tributary[[first, second]] += 0.5 * ell
    rows = [[4 * k + 1, 4 * k + 1, float(damping * t)] for k, t in enumerate(tributary) if damping * t > 0]
    nothing = _sparse([], size)
    return mbs.AddObject(
        ei.ObjectGenericODE2(
            nodeNumbers=list(nodes),
            massMatrix=_sparse([], size),
            stiffnessMatrix=_sparse([], size),
            dampingMatrix=_sparse(rows, size),
            forceVector=force.tolist(),
            jacobianUserFunction=lambda mbs, t, item, q, q_t, f_ode2, f_ode2_t: nothing,
        )
    )


def _sparse(triplets: list, size: int):
    """A size x size Exudyn sparse matrix from [row, column, value] triplets."""
    matrix = exu.MatrixContainer()
    matrix.SetWithSparseMatrix(triplets, size, size)
    return matrix


def _add_per_element_forces(
    mbs,
    ground_coordinate,
    nodes: list,
    elements: list,
    element_nodes: np.ndarray,
    lengths: np.ndarray,
    gravity: float,
    damping: float,
) -> None:
    """The same self-weight and damping as add_distributed_forces, item by
    item (mbs.distributed_forces = "per_element", the formulation before
    the single object, kept as its reference): a mass-proportional gravity
    load [m/s^2] per element and a vertical damper c * (tributary length) to
    ground per node."""
    for element in elements:
        marker = mbs.AddMarker(ei.MarkerBodyMass(bodyNumber=element))
        mbs.AddLoad(ei.LoadMassProportional(markerNumber=marker, loadVector=[0.0, -gravity, 0.0]))
    if damping <= 0:
        return
    tributary = np.zeros(len(nodes))
    np.add.at(tributary, element_nodes[:, 0], 0.5 * lengths)
    np.add.at(tributary, element_nodes[:, 1], 0.5 * lengths)
    for node, length in zip(nodes, tributary):
        mbs.AddObject(
            ei.CoordinateSpringDamper(
                markerNumbers=[ground_coordinate, coordinate_marker(mbs, node, 1)],
                stiffness=0.0,
                damping=float(damping * length),
            )
        )


def _add_anchors(mbs, scenario: Scenario, ground_coordinate, nodes: list) -> dict:
    """Pinned anchors (positions held at the chord's ends, slopes free); a
    counterweight end slides horizontally (at the height h) under the constant
    horizontal force S."""

    def hold(node, coordinate):
        return mbs.AddObject(
            ei.CoordinateConstraint(markerNumbers=[ground_coordinate, coordinate_marker(mbs, node, coordinate)])
        )

    constraints = {"left_x": hold(nodes[0], 0), "left_y": hold(nodes[0], 1), "right_y": hold(nodes[-1], 1)}
    if scenario.rope.right_anchor == "fixed":
        constraints["right_x"] = hold(nodes[-1], 0)
    else:
        mbs.AddLoad(ei.LoadCoordinate(markerNumber=coordinate_marker(mbs, nodes[-1], 0), load=scenario.rope.tension))
    return constraints


def set_prestrain(mbs, items: RopeItems, prestrain: float) -> None:
    """Set the reference axial strain of every element."""
    for element in items.elements:
        mbs.SetObjectParameter(element, "referenceAxialStrain", float(prestrain))
    items.prestrain = prestrain


def element_ends(q: np.ndarray, items: RopeItems) -> tuple[np.ndarray, np.ndarray]:
    """Absolute [x, y, x', y'] of each element's first and second node from
    the nodes' displacement coordinates q (shape (..., nodes, 4))."""
    first = np.take(q, items.element_nodes[:, 0], axis=-2)
    second = np.take(q, items.element_nodes[:, 1], axis=-2)
    first += _reference(items.x_ref[:-1], items.chord_slope)
    second += _reference(items.x_ref[1:], items.chord_slope)
    return first, second


def _reference(x: np.ndarray, chord: float) -> np.ndarray:
    """Reference [x, y, x', y'] on the chord of slope ``chord`` (the slope per reference arc length)."""
    cos_a = 1.0 / math.hypot(1.0, chord)
    one = np.ones_like(x)
    return np.column_stack([x, chord * x, cos_a * one, chord * cos_a * one])


def add_sliding_joint(mbs, marker, rope: RopeItems, x0: float, rotate: bool = False):
    """An ObjectJointSliding2D of ``marker`` on the rope over all elements (``rotate``: the marker's rotation
    tied to the cable's slope); the active marker and the data node [element index, sliding coordinate] start
    at the element holding x0, the sliding coordinate being the reference arc length along the chord."""
    markers = [mbs.AddMarker(ei.MarkerBodyCable2DCoordinates(bodyNumber=e)) for e in rope.elements]
    offsets = np.concatenate([[0.0], np.cumsum(rope.lengths)[:-1]])
    s0 = rope.reference_of(x0)  # the material under x0 (the start state is where the material will rest)
    start = int(np.clip(np.searchsorted(rope.x_ref, s0, side="right") - 1, 0, len(rope.elements) - 1))
    along = s0 * math.hypot(1.0, rope.chord_slope)
    data = mbs.AddNode(ei.NodeGenericData(initialCoordinates=[float(start), along], numberOfDataCoordinates=2))
    return mbs.AddObject(
        ei.ObjectJointSliding2D(
            markerNumbers=[marker, markers[start]],
            slidingMarkerNumbers=markers,
            slidingMarkerOffsets=offsets.tolist(),
            nodeNumber=data,
            useClassicalFormulation=True,
            constrainRotation=rotate,
        )
    )
