"""Output signals from the integrated states, vectorised over the output times."""

from __future__ import annotations

import numpy as np

from galerkin.supports import contact_force, rocker_points
from galerkin.system import RopeSystem


def contact_signals(system: RopeSystem, states: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Contact x (nt, r), mode shapes there (nt, r, N) and sheave forces (nt, r)."""
    tw, modes = system.tower, system.modes
    T, z, V, zd = system.split(states)
    nt = len(states)
    if tw.kind == "rocker":
        x, y = rocker_points(tw, z[:, :1])
        rate = zd[:, :1]
        xdot, ydot = -rate * (y - tw.pivot[1]), rate * (x - tw.pivot[0])
    else:
        x = np.broadcast_to(tw.sheave_x, (nt, tw.sheaves))
        y = tw.sheave_top + (z[:, : tw.dofs] if tw.kind == "sprung" else 0.0)
        xdot, ydot = np.zeros_like(x), (zd[:, : tw.dofs] if tw.kind == "sprung" else np.zeros_like(x))
    phi = modes.shapes(x)
    w = np.einsum("tjn,tn->tj", phi, T)
    w_rate = np.einsum("tjn,tn->tj", phi, V)
    if tw.kind == "rocker":  # the contact point slides along the rope
        w_rate += np.einsum("tjn,tn->tj", modes.slopes(x), T) * xdot
    return x, phi, contact_force(tw, y - w, ydot - w_rate)


def cabin_signals(system: RopeSystem, t: np.ndarray, states: np.ndarray, phi: np.ndarray,
                  forces: np.ndarray) -> dict[str, np.ndarray]:
    """cabin_x, cabin_y, rope_w_at_cabin and cabin_force (down +) on the output times."""
    cab, modes = system.cabin, system.modes
    zero = np.zeros_like(t)
    if not cab.present:
        return {"cabin_x": np.full_like(t, np.nan), "cabin_y": zero, "rope_w_at_cabin": zero, "cabin_force": zero}
    T, z, V, _ = system.split(states)
    xp = np.minimum(cab.start + cab.speed * t, cab.span)
    on = t < cab.exit_time
    shapes = modes.shapes(xp)
    wp = np.where(on, np.sum(shapes * T, axis=1), 0.0)
    if cab.load == "force":
        force, y = cab.weight + zero, wp
    elif cab.load == "oscillator":
        yc = z[:, system.tower.dofs]
        force, y = cab.stiffness * (wp - yc), np.where(on, yc, -cab.rest_offset)
    else:
        force, y = _inertial_force(system, xp, shapes, T, V, phi, forces), wp
    return {"cabin_x": xp, "cabin_y": y, "rope_w_at_cabin": wp, "cabin_force": np.where(on, force, 0.0)}


def _inertial_force(system, xp, shapes, T, V, phi, forces) -> np.ndarray:
    """m (g + d^2 w_p/dt^2) of the moving mass, from the same equations as the right-hand side."""
    modes, cab, g = system.modes, system.cabin, system.gravity
    v, m = cab.speed, cab.mass
    convective = 2 * v * np.sum(modes.slopes(xp) * V, axis=1) + v**2 * np.sum(modes.curvatures(xp) * T, axis=1)
    q = modes.gravity_load - modes.stiffness * T - modes.damping * V + np.einsum("tj,tjn->tn", forces, phi)
    q -= m * (g + convective)[:, None] * shapes
    u = shapes / modes.mass
    acc = q / modes.mass - u * (m * np.sum(u * q, axis=1) / (1.0 + m * np.sum(u * shapes, axis=1)))[:, None]
    return m * (g + np.sum(shapes * acc, axis=1) + convective)
