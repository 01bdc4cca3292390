"""The cable-way cabin built in Exudyn from rigid bodies (model family "mbs").

The system, in the world frame (x horizontal, y up, gravity -y), with the
track rope through the origin along e_t = (cos a, sin a), e_n = (sin a, -cos a):

- trolley: ``ObjectRigidBody2D`` held on the rope line by an
  ``ObjectJointPrismatic2D`` to the ground (axis e_t, rotation locked);
- bearing: rigid body in an ``ObjectJointPrismatic2D`` on the trolley (axis e_n,
  rotation locked), pushed along the guide by an ``ObjectConnectorSpringDamper``
  trolley-bearing (rest length r, stiffness cf, damping d);
- cabin: rigid body (mass m3, inertia I3, node at its centre of mass) hinged at
  the bearing by an ``ObjectJointRevolute2D``; an
  ``ObjectConnectorCoordinateSpringDamper`` on the rotation coordinates of
  bearing and cabin is the rotational damper Dbeta;
- towing rope: an ``ObjectConnectorSpringDamper`` (stiffness cs) from the
  trolley to a drum point, a ``MassPoint2D`` whose two coordinates are held by
  ``CoordinateConstraint`` objects: at rest for the static solve, at the
  velocity w0 R e_t for the run (the step switch-on). The spring's rest length
  ``TOW_LENGTH`` only sets where the drum point sits; on the straight rope it
  does not change the force cs (w0 R t - s).

The start is Exudyn's own static solution (from the undeformed reference
s = 0, u = 0), not a formula; during that solve only, the swing damper also
carries a rotational spring relaxed at beta = 0 (see STATIC_STIFFNESS_FACTOR). Trolley and bearing never turn (their rotation is
locked by the joints), so their rotary inertia does not enter the motion.
Outputs are read back from node sensors: s = p1.e_t, u = (p2 - p1).e_n - r,
beta = -(cabin rotation).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import cast

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np

from cableway.params import Cableway
from cableway.result import CablewayResult
from ropeway_spec.errors import SolverError

#: Integrator name -> Exudyn dynamic solver type (the one table of solvers).
INTEGRATORS = {
    "generalized_alpha": exu.DynamicSolverType.GeneralizedAlpha,
    "trapezoidal": exu.DynamicSolverType.TrapezoidalIndex2,
}
#: Rest length of the towing spring, m: keeps the drum point away from the
#: trolley so the spring's direction is always defined (any value > 1 m works).
TOW_LENGTH = 10.0
#: Rotary inertia given to the non-turning trolley and bearing, kg m^2 (any > 0).
LOCKED_INERTIA = 1.0
#: Newton tolerances of the static and dynamic solves (relative to the first residual).
NEWTON_RTOL = 1.0e-10
#: Rotational stiffness of the cabin damper during the static solve only, in
#: units of the hanging cabin's gravity stiffness m3 g l. Exudyn's revolute-joint
#: Jacobian lacks the hinge load's geometric stiffness, so without this spring
#: Newton's first Jacobian is singular in the cabin angle and later steps
#: amplify round-off there by m3 g l / (spring stiffness). The spring is relaxed
#: at beta = 0, so it does not move an equilibrium at beta = 0; that beta = 0 is
#: the equilibrium without it is checked by running from the start with the
#: drum off (tests).
STATIC_STIFFNESS_FACTOR = 10.0


@dataclass(frozen=True)
class Model:
    """The assembled system, the node and object numbers needed later and its geometry."""

    container: exu.SystemContainer
    """Owner of ``mbs``; kept so the system outlives this call."""
    mbs: exu.MainSystem
    nodes: dict[str, int]
    sensors: dict[str, tuple[int, int]]
    """Coordinate and velocity sensor of every body node."""
    drum_constraints: tuple[int, int]
    swing_damper: int
    e_t: np.ndarray
    e_n: np.ndarray
    references: dict[str, np.ndarray]
    """Reference coordinates [x, y, (theta)] of every node."""


def _rigid_body(mbs: exu.MainSystem, position: np.ndarray, mass: float, inertia: float) -> tuple[int, int]:
    node = mbs.AddNode(eii.NodeRigidBody2D(referenceCoordinates=[position[0], position[1], 0.0]))
    body = mbs.AddObject(eii.ObjectRigidBody2D(mass=mass, inertia=inertia, nodeNumber=node))
    return node, body


def _marker(mbs: exu.MainSystem, body: int, local: tuple[float, float] = (0.0, 0.0)) -> int:
    return mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=body, localPosition=[local[0], local[1], 0.0]))


def _gravity(mbs: exu.MainSystem, body: int, g: float) -> None:
    marker = mbs.AddMarker(eii.MarkerBodyMass(bodyNumber=body))
    mbs.AddLoad(eii.LoadMassProportional(markerNumber=marker, loadVector=[0.0, -g, 0.0]))


def build(cw: Cableway) -> Model:
    """The Exudyn system in its undeformed reference (s = 0, u = 0, beta = 0), drum at rest,
    set up for the static solve."""
    a = math.radians(cw.alpha)
    e_t, e_n = np.array([math.cos(a), math.sin(a)]), np.array([math.sin(a), -math.cos(a)])
    refs = {
        "trolley": np.zeros(2),
        "bearing": cw.r * e_n,
        "cabin": cw.r * e_n + np.array([0.0, -cw.l]),
        "drum": TOW_LENGTH * e_t,
    }
    container = exu.SystemContainer()
    mbs = container.AddSystem()
    ground = mbs.AddObject(eii.ObjectGround())
    n1, b1 = _rigid_body(mbs, refs["trolley"], cw.m1, LOCKED_INERTIA)
    n2, b2 = _rigid_body(mbs, refs["bearing"], cw.m2, LOCKED_INERTIA)
    n3, b3 = _rigid_body(mbs, refs["cabin"], cw.m3, cw.I3)
    m1, m2 = _marker(mbs, b1), _marker(mbs, b2)
    mbs.AddObject(
        eii.ObjectJointPrismatic2D(
            markerNumbers=[_marker(mbs, ground), m1], axisMarker0=[*e_t, 0.0], normalMarker1=[*e_n, 0.0]
        )
    )
    mbs.AddObject(
        eii.ObjectJointPrismatic2D(markerNumbers=[m1, m2], axisMarker0=[*e_n, 0.0], normalMarker1=[*e_t, 0.0])
    )
    mbs.AddObject(
        eii.ObjectConnectorSpringDamper(markerNumbers=[m1, m2], referenceLength=cw.r, stiffness=cw.cf, damping=cw.d)
    )
    mbs.AddObject(eii.ObjectJointRevolute2D(markerNumbers=[m2, _marker(mbs, b3, (0.0, cw.l))]))
    rotations = [mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n, coordinate=2)) for n in (n2, n3)]
    swing_damper = mbs.AddObject(
        eii.ObjectConnectorCoordinateSpringDamper(
            markerNumbers=rotations, stiffness=STATIC_STIFFNESS_FACTOR * cw.m3 * cw.g * cw.l, damping=cw.Dbeta
        )
    )
    drum_node, drum_constraints = _drum(mbs, refs["drum"], m1, cw.cs)
    for body in (b1, b2, b3):
        _gravity(mbs, body, cw.g)
    nodes = {"trolley": n1, "bearing": n2, "cabin": n3, "drum": drum_node}
    sensors = {name: _sensors(mbs, nodes[name]) for name in ("trolley", "bearing", "cabin")}
    mbs.Assemble()
    return Model(container, mbs, nodes, sensors, drum_constraints, swing_damper, e_t, e_n, refs)


def _drum(mbs: exu.MainSystem, position: np.ndarray, trolley_marker: int, cs: float) -> tuple[int, tuple[int, int]]:
    """The towing rope's end on the drum: a point held by two coordinate constraints."""
    node = mbs.AddNode(eii.NodePoint2D(referenceCoordinates=list(position)))
    body = mbs.AddObject(eii.MassPoint2D(mass=1.0, nodeNumber=node))
    point = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body))
    mbs.AddObject(
        eii.ObjectConnectorSpringDamper(markerNumbers=[trolley_marker, point], referenceLength=TOW_LENGTH, stiffness=cs)
    )
    fixed = mbs.AddNode(eii.NodePointGround())
    anchor = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=fixed, coordinate=0))
    constraints = tuple(
        mbs.AddObject(
            eii.CoordinateConstraint(
                markerNumbers=[anchor, mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=node, coordinate=i))]
            )
        )
        for i in (0, 1)
    )
    return node, constraints


def _settings(cw: Cableway, step: float, steps: int) -> exu.SimulationSettings:
    settings = exu.SimulationSettings()
    settings.solution.file.write = False
    settings.solution.sensors.writePeriod = cw.output_step
    settings.show.computationTime = False
    settings.show.statistics = False
    settings.staticSolver.verboseMode = 0
    settings.staticSolver.newton.relativeTolerance = NEWTON_RTOL
    settings.timeIntegration.verboseMode = 0
    settings.timeIntegration.endTime = steps * step
    settings.timeIntegration.numberOfSteps = steps
    settings.timeIntegration.newton.relativeTolerance = NEWTON_RTOL
    settings.timeIntegration.generalizedAlpha.spectralRadius = cw.mbs_spectral_radius
    return settings


def step_size(cw: Cableway) -> float:
    """The largest step <= mbs_step that divides output_step, s (outputs fall on steps)."""
    return cw.output_step / math.ceil(cw.output_step / cw.mbs_step - 1e-9)


def _static_solve(model: Model, settings: exu.SimulationSettings) -> None:
    try:
        ok = exu.SolveStatic(model.mbs, settings)
    except RuntimeError as exc:
        raise SolverError(f"Exudyn static solve: {exc}") from exc
    if not ok:
        raise SolverError("Exudyn static solve did not converge")


def start_from_equilibrium(model: Model, cw: Cableway) -> None:
    """Solve the static equilibrium, displace it by the offsets, switch the drum on."""
    settings = _settings(cw, step_size(cw), 1)
    _static_solve(model, settings)
    mbs = model.mbs
    for name, node in model.nodes.items():
        q = np.array(mbs.GetNodeOutput(node, exu.OutputVariableType.Coordinates))
        mbs.SetNodeParameter(node, "initialCoordinates", list(q + _offset(model, cw, name)))
    v = cw.drum_speed * model.e_t
    mbs.SetNodeParameter(model.nodes["drum"], "initialVelocities", list(v))
    mbs.SetObjectParameter(model.swing_damper, "stiffness", 0.0)
    for constraint, speed in zip(model.drum_constraints, v):
        mbs.SetObjectParameter(constraint, "velocityLevel", True)
        mbs.SetObjectParameter(constraint, "offset", float(speed))
    mbs.Assemble()


def _offset(model: Model, cw: Cableway, name: str) -> np.ndarray:
    """Displacement of a node's coordinates for the initial offsets (zero by default)."""
    shift = cw.s_offset * model.e_t
    if name == "trolley":
        return np.array([*shift, 0.0])
    if name == "drum":
        return np.zeros(2)
    shift = shift + cw.u_offset * model.e_n
    if name == "bearing":
        return np.array([*shift, 0.0])
    beta = math.radians(cw.beta_offset)  # the cabin turns about the hinge, l above its centre
    swing = cw.l * np.array([-math.sin(beta), 1.0 - math.cos(beta)])
    return np.array([*(shift + swing), -beta])


def _sensors(mbs: exu.MainSystem, node: int) -> tuple[int, int]:
    """Coordinate and velocity sensors of a node, stored in memory."""
    return tuple(
        mbs.AddSensor(eii.SensorNode(nodeNumber=node, storeInternal=True, writeToFile=False, outputVariableType=kind))
        for kind in (exu.OutputVariableType.Coordinates, exu.OutputVariableType.Coordinates_t)
    )


@dataclass(frozen=True)
class Motion:
    """Positions and velocities of the bodies on the output grid (world frame, SI)."""

    t: np.ndarray
    position: dict[str, np.ndarray]
    """Node position [x, y] per body, shape (nt, 2), m."""
    velocity: dict[str, np.ndarray]
    """Node velocity per body, shape (nt, 2), m/s."""
    cabin_rotation: np.ndarray
    """Cabin rotation (counter-clockwise), rad."""
    cabin_rate: np.ndarray
    """Cabin angular velocity, rad/s."""
    step: float
    """Time step used, s."""


def run(cw: Cableway) -> Motion:
    """Build, solve the equilibrium, integrate; the bodies' motion on the output grid.

    Raises :class:`SolverError` with Exudyn's message when a solve fails.
    """
    model = build(cw)
    start_from_equilibrium(model, cw)
    step = step_size(cw)
    steps = round(cw.duration / step)
    settings = _settings(cw, step, steps)
    try:
        ok = exu.SolveDynamic(model.mbs, settings, solverType=INTEGRATORS[cw.mbs_solver])
    except RuntimeError as exc:
        raise SolverError(f"Exudyn {cw.mbs_solver}: {exc}") from exc
    if not ok:
        raise SolverError(f"Exudyn {cw.mbs_solver} did not converge")
    return _motion(model, cw, step)


def _motion(model: Model, cw: Cableway, step: float) -> Motion:
    count = int(np.floor(cw.duration / cw.output_step + 1e-9)) + 1
    position, velocity = {}, {}
    for name, (coords, rates) in model.sensors.items():
        # Exudyn's stub types GetSensorStoredData as ArrayLike; it returns an ndarray
        q = _on_grid(cast(np.ndarray, model.mbs.GetSensorStoredData(coords)), cw.output_step, count)
        qd = _on_grid(cast(np.ndarray, model.mbs.GetSensorStoredData(rates)), cw.output_step, count)
        position[name] = model.references[name] + q[:, 1:3]
        velocity[name] = qd[:, 1:3]
        if name == "cabin":
            rotation, rate = q[:, 3], qd[:, 3]
    return Motion(np.arange(count) * cw.output_step, position, velocity, rotation, rate, step)


def _on_grid(data: np.ndarray, output_step: float, count: int) -> np.ndarray:
    """The stored sensor rows at t_k = k output_step (checked, not interpolated)."""
    index = np.rint(data[:, 0] / output_step).astype(int)
    rows = np.full(count, -1)
    for row, k in enumerate(index):
        if 0 <= k < count and abs(data[row, 0] - k * output_step) < 1e-9 and rows[k] < 0:
            rows[k] = row
    if (rows < 0).any():
        raise SolverError(f"Exudyn sensors missed {int((rows < 0).sum())} output times")
    return data[rows]


def energy(cw: Cableway, motion: Motion) -> np.ndarray:
    """Total energy with the drum at rest, J: kinetic, gravity, both springs."""
    masses = {"trolley": cw.m1, "bearing": cw.m2, "cabin": cw.m3}
    kinetic = 0.5 * cw.I3 * motion.cabin_rate**2
    gravity = np.zeros_like(motion.t)
    for name, mass in masses.items():
        kinetic = kinetic + 0.5 * mass * np.sum(motion.velocity[name] ** 2, axis=1)
        gravity = gravity + mass * cw.g * motion.position[name][:, 1]
    hinge_to_trolley = np.linalg.norm(motion.position["bearing"] - motion.position["trolley"], axis=1)
    drum = TOW_LENGTH * np.array([math.cos(math.radians(cw.alpha)), math.sin(math.radians(cw.alpha))])
    tow = np.linalg.norm(drum - motion.position["trolley"], axis=1)
    springs = 0.5 * cw.cf * (hinge_to_trolley - cw.r) ** 2 + 0.5 * cw.cs * (tow - TOW_LENGTH) ** 2
    return kinetic + gravity + springs


def simulate(cw: Cableway) -> CablewayResult:
    """Run from Exudyn's static equilibrium (plus offsets); outputs on the grid."""
    start = time.perf_counter()
    motion = run(cw)
    wall = time.perf_counter() - start
    a = math.radians(cw.alpha)
    e_t, e_n = np.array([math.cos(a), math.sin(a)]), np.array([math.sin(a), -math.cos(a)])
    s = motion.position["trolley"] @ e_t
    u = (motion.position["bearing"] - motion.position["trolley"]) @ e_n - cw.r
    excursion = s - (cw.drum_speed * motion.t + cw.s0)
    solver = {
        "solver": cw.mbs_solver,
        "step": motion.step,
        "spectral_radius": cw.mbs_spectral_radius,
        "newton_relative_tolerance": NEWTON_RTOL,
    }
    return CablewayResult(
        model="mbs",
        t=motion.t,
        s=s,
        u=u,
        beta_deg=-np.degrees(motion.cabin_rotation),
        excursion=excursion,
        energy=energy(cw, motion),
        wall_time_s=wall,
        solver=solver,
    )
