"""Static equilibrium: unilateral contact, sprung sheave heights, rocker balance.

With the cabin's weight P = m g at x_p (every load model weighs the same at
rest), the truncated modal equilibrium K T = E_g - P phi(x_p) + sum_i phi(x_i)
F_i is condensed onto the contact points: w_i = w_free,i + G F with the modal
flexibility G = Phi K^-1 Phi^T plus the residual compliance R of the modes
beyond N (galerkin.residual; with it G is the string's exact flexibility), and
w_free including the cabin weight's residual part. Active contacts obey the law
F_i = k_i (y_i - w_i) (galerkin.contact)
(sprung: the series of contact and sheave spring, y_i the unloaded height);
the active set is iterated until no active contact pulls and no free one
penetrates. The rocker angle is the root of the pivot moment M(phi), found by
bracketing outward from phi = 0 and Brent's method; a stable equilibrium
needs dM/dphi < 0 there and at least one sheave in contact. A battery's beam
angles are the root of its generalized forces Q(theta) (galerkin.battery),
found by Powell's hybrid method from level beams; stable where -dQ/dtheta is
positive definite.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from itertools import count

import numpy as np
from scipy.optimize import brentq

from galerkin import battery
from galerkin.contact import contact_force, presses
from galerkin.supports import above_chord, contact_points, rocker_moment, rocker_points
from galerkin.system import RopeSystem
from ropeway_spec.errors import ScenarioError, SolverError

#: Largest rocker angle searched for an equilibrium, rad (small-slope model).
MAX_ROCKER_ANGLE = 0.2
#: Largest change of a beam angle in one Newton step of the battery, rad.
MAX_BATTERY_STEP = 0.01
#: Newton steps allowed for the battery's beam angles.
MAX_BATTERY_ITERATIONS = 60
#: Relative residual the static solution must reach.
RESIDUAL_TOL = 1e-9
#: Static solves allowed for the carriage's trolley position, and the change that ends them, m.
SETTLE_SOLVES, SETTLE_TOL = 8, 1e-11


@dataclass(frozen=True, eq=False)
class StaticState:
    """The static solution in model coordinates."""

    T: np.ndarray
    """Modal amplitudes, m."""
    z: np.ndarray
    """Support and cabin coordinates (see galerkin.system)."""
    contact_x: np.ndarray
    """Contact point x, m."""
    contact_y: np.ndarray
    """Contact point heights above the chord, m (absolute on a level span; galerkin.supports)."""
    forces: np.ndarray
    """Sheave forces on the rope, N."""
    cabin_force: float
    """Cabin weight on the rope, N (0 without a cabin on the rope)."""
    residual: float
    """Largest relative residual of force and moment balance."""
    evaluations: int
    """Number of condensed contact solves."""


def cabin_load(system: RopeSystem) -> tuple[np.ndarray, np.ndarray]:
    """(x_p, P) of the cabin's points at rest on the rope, m and N down, shape (rows,); P = 0 without one.

    The carriage: its wheels at x -+ b/2 with their shares of the weight (``Cabin.shares``).
    """
    cab = system.cabin
    if not cab.on_rope(0.0):
        return np.array([cab.span]), np.zeros(1)
    if cab.vehicle is not None:
        return cab.vehicle.wheels(cab.start), cab.weight * np.asarray(cab.shares, float)
    return np.array([cab.start]), np.array([cab.weight])


def contact_equilibrium(system: RopeSystem, x: np.ndarray, y: np.ndarray, k: float) -> tuple[np.ndarray, np.ndarray]:
    """Modal amplitudes and contact forces (up on the rope) for given contact points, (T, F)."""
    modes = system.modes
    xp, load = cabin_load(system)
    phi, phip = modes.shapes(x), modes.shapes(xp)
    free = (modes.gravity_load - load @ phip) / modes.stiffness
    # the residual compliance R joins the modal one; the cabin weight (-P up) adds its R part to the gap
    flex = (phi / modes.stiffness) @ phi.T + system.compliance(x, x, phi, phi)
    gap = y - phi @ free + system.compliance(x, xp, phi, phip) @ load
    # hold-down rollers (side -1): the mirrored law, penetration w - y (all contacts share the side: flex stays)
    side = system.tower.side
    gap = side * gap
    active = gap > 0
    forces = np.zeros(len(x))
    for _ in range(2 ** len(x) + 2):
        forces[:] = 0.0
        if active.any():
            matrix = flex[np.ix_(active, active)] + np.eye(active.sum()) / k
            forces[active] = np.linalg.solve(matrix, gap[active])
        penetration = gap - flex @ forces
        # an active contact stays while it pushes; a free one closes where its law would press
        new = np.where(active, forces > 0, presses(penetration, contact_force(k, penetration)))
        if np.array_equal(new, active):
            return free + (phi.T @ (side * forces)) / modes.stiffness, side * forces
        active = new
    raise SolverError("static contact: the active set of the sheaves did not settle")


def point_load(system: RopeSystem, x: np.ndarray, forces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All static point forces on the rope: (points, upward forces), the contacts then the cabin."""
    xp, load = cabin_load(system)
    return np.append(x, xp), np.append(forces, -load)


def solve(system: RopeSystem) -> StaticState:
    """The static equilibrium of a system (raises ScenarioError for a rocker without one)."""
    tw = system.tower
    if tw.kind == "rocker":
        return _rocker(system)
    if tw.tree is not None:
        return _battery(system)
    x, y, _, _ = contact_points(tw, np.zeros(tw.dofs), np.zeros(tw.dofs))
    k = tw.contact_stiffness
    if tw.kind == "sprung":  # contact and sheave spring in series
        k = k * tw.spring_stiffness / (k + tw.spring_stiffness)
    T, forces = contact_equilibrium(system, x, y, k)
    z = -forces / tw.spring_stiffness if tw.kind == "sprung" else np.zeros(0)
    y = y + z if tw.kind == "sprung" else y
    return _finish(system, T, z, x, y, forces, 1)


def equilibrium(system: RopeSystem) -> tuple[RopeSystem, StaticState]:
    """:func:`solve`, with the carriage's trolley at its static x and its wheels' shares of the weight.

    The vehicle's static rows (galerkin.carriage.Carriage.static_loads) give the
    towing force, hence x0 = x_d0 - s / cs, and the wheel forces from the
    wheels' heights and the rope's mean slopes there; those barely change with
    x0 and the shares (3e-4 m on the carriage scenario), so the fixed point
    settles in a few solves.
    """
    state = solve(system)
    vehicle = system.cabin.vehicle
    if vehicle is None:
        return system, state
    for _ in range(SETTLE_SOLVES):
        cab, nt = system.cabin, system.tower.dofs
        points = point_load(system, state.contact_x, state.forces)
        wheels = vehicle.wheels(cab.start)
        slopes = np.array([system.slope(state.T, float(xw), *points) for xw in wheels])
        gap, forces, _ = vehicle.static_loads(float(state.z[nt + 1]), float(state.z[nt + 2]), slopes)
        x0, shares = vehicle.rest - gap, (float(-forces[0] / cab.weight), float(-forces[1] / cab.weight))
        if abs(x0 - cab.start) <= SETTLE_TOL and np.allclose(shares, cab.shares, rtol=0.0, atol=SETTLE_TOL):
            return system, state
        system = dataclasses.replace(system, cabin=dataclasses.replace(cab, start=x0, shares=shares))
        state = solve(system)
    raise SolverError(f"static equilibrium: the carriage's trolley did not settle in {SETTLE_SOLVES} solves")


def _rocker(system: RopeSystem) -> StaticState:
    tw, g = system.tower, system.gravity
    calls = count(1)

    def points(phi: float) -> tuple[np.ndarray, np.ndarray]:
        x, y = rocker_points(tw, phi)
        return x, above_chord(tw, x, y)

    def moment(phi: float) -> float:
        next(calls)
        x, y = points(phi)
        _, forces = contact_equilibrium(system, x, y, tw.contact_stiffness)
        return rocker_moment(tw, phi, x, forces, g)

    phi = _moment_root(moment)
    x, y = points(phi)
    T, forces = contact_equilibrium(system, x, y, tw.contact_stiffness)
    if not (tw.side * forces > 0).any():
        raise ScenarioError(
            "support: the rope is off both rocker sheaves, so the rocker has no stable "
            "equilibrium (check support.pivot, support.axle_height, support.sheave_radius)"
        )
    step = 1e-7
    slope = (moment(phi + step) - moment(phi - step)) / (2 * step)
    if not slope < 0:
        raise ScenarioError(
            f"support: the rocker's equilibrium at {phi:.4g} rad is unstable (dM/dphi = "
            f"{slope:.3g} N m/rad >= 0; check support.axle_height, support.body_mass, support.pivot)"
        )
    return _finish(system, T, np.array([phi]), x, y, forces, next(calls) - 1)


def _battery(system: RopeSystem) -> StaticState:
    tw, g = system.tower, system.gravity
    tree, calls = tw.tree, count(1)
    assert tree is not None, "a battery has its tree"
    rest = np.zeros(tree.beams)

    def solved(theta: np.ndarray) -> tuple[np.ndarray, ...]:
        next(calls)
        x, y, _, _ = battery.contact_points(tree, theta, rest)
        y = above_chord(tw, x, y)
        T, forces = contact_equilibrium(system, x, y, tw.contact_stiffness)
        return x, y, T, forces

    def moments(theta: np.ndarray) -> np.ndarray:
        return battery.static_moments(tree, theta, solved(theta)[3], g)

    theta = _newton(moments, rest)
    if not np.all(np.isfinite(theta)) or np.max(np.abs(theta)) > MAX_ROCKER_ANGLE:
        raise ScenarioError(
            f"support: the battery has no static equilibrium with every beam within {MAX_ROCKER_ANGLE} rad "
            "of level (check support.pivot and support.level)"
        )
    x, y, T, forces = solved(theta)
    if not (tw.side * forces > 0).any():
        raise ScenarioError("support: the rope is off every roller of the battery (check support.pivot, support.level)")
    _battery_stability(-_derivative(moments, theta))
    return _finish(system, T, theta, x, y, forces, next(calls) - 1)


def _derivative(moments, theta: np.ndarray, step: float = 1e-7) -> np.ndarray:
    """dQ/dtheta by central differences, N m/rad."""
    return np.array(
        [(moments(theta + step * e) - moments(theta - step * e)) / (2 * step) for e in np.eye(len(theta))]
    ).T


def _newton(moments, theta: np.ndarray) -> np.ndarray:
    """Newton's method from level beams, each step at most MAX_BATTERY_STEP per beam (the moments
    have other roots, beams turned until a roller lifts off, that an unlimited step can reach)."""
    for _ in range(MAX_BATTERY_ITERATIONS):
        step = np.linalg.solve(_derivative(moments, theta), moments(theta))
        theta = theta - step * min(1.0, MAX_BATTERY_STEP / max(float(np.abs(step).max()), 1e-300))
        if np.abs(step).max() < 1e-13 or np.abs(theta).max() > MAX_ROCKER_ANGLE:
            break
    return theta


def _battery_stability(stiffness: np.ndarray) -> None:
    """Refuse an unstable battery equilibrium: the stiffness -dQ/dtheta must be positive definite."""
    lowest = float(np.linalg.eigvalsh(0.5 * (stiffness + stiffness.T)).min())
    if not lowest > 0:
        raise ScenarioError(
            f"support: the battery's equilibrium is unstable (lowest rotational stiffness {lowest:.3g} N m/rad; "
            "check support.level axle_height and mass, support.pivot)"
        )


def _moment_root(moment) -> float:
    """The first zero of the pivot moment, marching from phi = 0 in its direction."""
    m0 = moment(0.0)
    if m0 == 0.0:
        return 0.0
    direction = math.copysign(1.0, m0)
    previous, phi = 0.0, 1e-5
    while phi <= MAX_ROCKER_ANGLE:
        if math.copysign(1.0, moment(direction * phi)) != direction:
            a, b = sorted((direction * previous, direction * phi))
            return brentq(moment, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
        previous, phi = phi, 2 * phi
    raise ScenarioError(
        f"support: the rocker has no static equilibrium within |phi| <= {MAX_ROCKER_ANGLE} rad "
        f"(the pivot moment keeps the sign of {m0:.4g} N m; check support.pivot, "
        "support.axle_height, support.body_mass, support.sheave_mass)"
    )


def _finish(system, T, z, x, y, forces, evaluations) -> StaticState:
    """Add the oscillator coordinate, check the residual, return the state."""
    cab = system.cabin
    xp, load = cabin_load(system)
    residual = _residual(system, T, z, xp, load, forces)
    if not residual <= RESIDUAL_TOL:
        raise SolverError(f"static equilibrium: relative residual {residual:.3g} above {RESIDUAL_TOL:g}")
    if system.tower.side < 0:
        _check_under_rollers(system, T, x, y, forces)
    if cab.dofs:
        w_p = system.deflection(T, xp, *point_load(system, x, forces))
        vehicle = cab.vehicle  # the carriage: wheels on the rope, bearing spring loaded, cabin hanging
        if vehicle is not None:
            theta = vehicle.axis_angle(w_p[0], w_p[1])
            z = np.append(z, [cab.start, *w_p, vehicle.rest_deflection(theta), 0.0])
        else:
            z = np.append(z, [w_p[0] - cab.rest_offset])
    return StaticState(
        T=T,
        z=z,
        contact_x=x,
        contact_y=y,
        forces=forces,
        cabin_force=float(load.sum()),
        residual=residual,
        evaluations=evaluations,
    )


def _check_under_rollers(system: RopeSystem, T: np.ndarray, x: np.ndarray, y: np.ndarray, forces: np.ndarray) -> None:
    """Refuse a rope resting above a hold-down roller: pressed into it from below by more than half its radius
    (the penalty law cannot tell the rope on top of the roller from the rope far into it)."""
    depth = system.deflection(T, x, *point_load(system, x, forces)) - y
    radius = system.tower.sheave_radius
    for i in np.flatnonzero(depth > 0.5 * radius):
        raise ScenarioError(
            f"support.side: the rope rests above hold-down roller {i + 1} (at x = {x[i]:.4g} m it is "
            f"{depth[i]:.3g} m into it from below, more than half the radius {radius:g} m; raise the roller "
            'or use support.side = "above")'
        )


def _residual(system, T, z, xp, load, solved) -> float:
    """Largest relative residual of the modal force balance and the rocker moment.

    The contact laws are re-evaluated at the state (coordinates z, the
    corrected deflections with the solved forces' residual part).
    """
    modes, tw = system.modes, system.tower
    zeros = np.zeros(tw.dofs)
    x_now, y_now, _, _ = contact_points(tw, z[: tw.dofs], zeros)
    phi = modes.shapes(x_now)
    w = system.deflection(T, x_now, *point_load(system, x_now, solved))
    penetration = tw.side * (y_now - w)  # mirrored for hold-down rollers
    law = contact_force(system.tower.contact_stiffness, penetration)
    forces = tw.side * np.where(presses(penetration, law), law, 0.0)
    balance = modes.gravity_load - load @ modes.shapes(xp) + forces @ phi - modes.stiffness * T
    scale = np.abs(modes.gravity_load).sum() + np.abs(load).sum() + np.abs(forces).sum()
    residual = float(np.abs(balance).max() / scale)
    if tw.kind == "sprung":
        residual = max(residual, float(np.abs(tw.spring_stiffness * z + forces).max() / scale))
    if tw.tree is not None:
        reach = float(np.abs(x_now - tw.tree.pivot[0]).max())
        moments = battery.static_moments(tw.tree, z[: tw.dofs], forces, system.gravity)
        residual = max(residual, float(np.abs(moments).max()) / (reach * scale))
    if tw.kind == "rocker":
        lever = np.abs(x_now - tw.pivot[0]).max()
        moment = rocker_moment(tw, z[0], x_now, forces, system.gravity)
        residual = max(residual, abs(moment) / (lever * scale))
    return residual
