"""Output signals from the integrated states, vectorised over the output times."""

from __future__ import annotations

import numpy as np

from galerkin.system import PointForces, RopeSystem


def point_signals(system: RopeSystem, t: np.ndarray, states: np.ndarray) -> PointForces:
    """The point forces (sheave contacts, then the cabin's) at every output time, shapes (nt, r)."""
    T, z, V, zd = system.split(states)
    return system.points(t, T, z, V, zd, _on(system, t))


def _on(system: RopeSystem, t: np.ndarray) -> np.ndarray:
    """(nt, cabins): whether each cabin loads the rope at each output time."""
    return np.column_stack([t < c.exit_time if c.present else np.zeros(len(t), bool) for c in system.cabins])


def cabin_signals(
    system: RopeSystem, t: np.ndarray, states: np.ndarray, pf: PointForces, index: int = 0
) -> dict[str, np.ndarray]:
    """Cabin ``index``'s cabin_x, cabin_y, rope_w_at_cabin (absolute heights, m) and cabin_force (down +, N)
    on the output times."""
    cab, dof = system.cabins[index], system.cabin_dof(index)
    zero = np.zeros_like(t)
    if not cab.present:
        return {"cabin_x": np.full_like(t, np.nan), "cabin_y": zero, "rope_w_at_cabin": zero, "cabin_force": zero}
    T, z, V, _ = system.split(states)
    row = system.cabin_rows(system.included(_on(system, t)))[index]
    if cab.vehicle is not None:  # the trolley's centre, on the chord of its wheels (each held to its rope point)
        wheels = z[:, dof + 1 : dof + 3].mean(axis=1) + system.chord(z[:, dof])
        force = -pf.forces[:, row : row + 2].sum(axis=1)
        return {"cabin_x": z[:, dof], "cabin_y": wheels, "rope_w_at_cabin": wheels, "cabin_force": force}
    xp = system.cabin_point(t, z, index)[0][..., 0]
    on = t < cab.exit_time
    point = cab.load in ("force", "oscillator") and row >= 0
    # the cabin's row of the point forces is sin(k x_p) already (a contiguous copy, as modes.shapes gives)
    shapes = np.ascontiguousarray(pf.phi[:, row]) if point else system.modes.shapes(xp)
    wp = np.where(on, system.point_deflection(T, xp, shapes, pf), 0.0)
    if cab.load == "force":
        force, y = cab.weight + zero, wp
    elif cab.sprung:  # the oscillator, or the mass on the tail (at y_c = w_p)
        yc = z[:, dof]
        force, y = -pf.forces[:, row], np.where(on, yc, -cab.rest_offset)
    else:
        force, y = _inertial_force(system, xp, shapes, T, V, pf, cab), wp
    chord = system.chord(xp)  # absolute heights (the right anchor's once the cabin has left)
    return {"cabin_x": xp, "cabin_y": y + chord, "rope_w_at_cabin": wp + chord, "cabin_force": np.where(on, force, 0.0)}


def _inertial_force(system, xp, shapes, T, V, pf: PointForces, cab) -> np.ndarray:
    """m (g + d^2 w_p/dt^2) of the moving mass ``cab``, from the same equations as the right-hand side."""
    modes, g = system.modes, system.gravity
    v, m = cab.speed, cab.mass
    convective = 2 * v * np.sum(modes.slopes(xp) * V, axis=1) + v**2 * np.sum(modes.curvatures(xp) * T, axis=1)
    q = modes.gravity_load - modes.stiffness * T - modes.damping * V + np.einsum("tj,tjn->tn", pf.forces, pf.phi)
    q -= m * (g + convective)[:, None] * shapes
    u = shapes / modes.mass
    acc = q / modes.mass - u * (m * np.sum(u * q, axis=1) / (1.0 + m * np.sum(u * shapes, axis=1)))[:, None]
    return m * (g + np.sum(shapes * acc, axis=1) + convective)


def carriage_signals(system: RopeSystem, t: np.ndarray, states: np.ndarray) -> dict[str, np.ndarray]:
    """The carriage's own signals (ropeway_spec.results.CARRIAGE_SIGNALS) on the output times.

    The accelerations come from the right-hand side at each output state, so
    they are the equations' own, not differences of samples.
    """
    vehicle, nt = system.cabin.vehicle, system.towers.dofs
    assert vehicle is not None, "only the carriage has these signals"
    _, z, _, zd = system.split(states)
    q, qd = z[:, nt : nt + 5], zd[:, nt : nt + 5]
    f = system.rhs(True)
    qdd = np.array([f(float(ti), yi)[-5:] for ti, yi in zip(t, states)]).reshape(-1, 5)
    acc = vehicle.cabin_acceleration(q, qd, qdd)
    drive = vehicle.drive(t)
    return {
        "cabin_swing_angle": q[:, 4],
        "cabin_bearing_deflection": q[:, 3],
        "cabin_excursion": (q[:, 0] - drive) * vehicle.stretch,  # along the rope
        "cabin_acceleration_x": acc[:, 0],
        "cabin_acceleration_y": acc[:, 1],
        "towing_force": vehicle.cs * vehicle.stretch * (drive - q[:, 0]),
    }
