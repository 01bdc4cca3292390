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
found by Newton's method from level beams; stable where -dQ/dtheta is
positive definite. Several towers (galerkin.supports.Towers): every contact
of every tower in the one condensed solve, and every beam angle of every tower
one unknown of the same root (one angle in all: the rocker's bracketing; more:
Newton's method on all together), each tower's moments its own rows.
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
from galerkin.modes import TensionSteps
from galerkin.supports import contact_points, rocker_moment
from galerkin.system import RopeSystem
from ropeway_spec.errors import ScenarioError, SolverError

#: Largest rocker angle searched for an equilibrium, rad (small-slope model).
MAX_ROCKER_ANGLE = 0.2
#: Largest change of a beam angle in one Newton step of the battery, rad.
MAX_BATTERY_STEP = 0.01
#: Newton steps allowed for the battery's beam angles.
MAX_BATTERY_ITERATIONS = 60
#: A kept derivative is formed afresh when a full Newton step is not this much shorter than the last.
FRESH_DERIVATIVE = 0.25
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
    """Cabin weight on the rope, N (0 without a cabin on the rope; several cabins: all of them)."""
    residual: float
    """Largest relative residual of force and moment balance."""
    evaluations: int
    """Number of condensed contact solves."""
    cabin_forces: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    """Each cabin's weight on the rope, N, in cabin order (0 for a cabin off the rope)."""


def cabin_load(system: RopeSystem) -> tuple[np.ndarray, np.ndarray]:
    """(x_p, P) of the cabins' points at rest on the rope, m and N down, shape (rows,), cabin after cabin;
    P = 0 for a cabin off the rope (one point at L).

    The carriage: its wheels at x -+ b/2 with their shares of the weight (``Cabin.shares``).
    """
    parts = [_one_load(cab) for cab in system.cabins]
    if len(parts) == 1:
        return parts[0]
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def _one_load(cab) -> tuple[np.ndarray, np.ndarray]:
    """(x_p, P) of one cabin's points at rest (see :func:`cabin_load`)."""
    if not cab.on_rope(0.0):
        return np.array([cab.span]), np.zeros(1)
    if cab.vehicle is not None:
        return cab.vehicle.wheels(cab.start), cab.weight * np.asarray(cab.shares, float)
    return np.array([cab.start]), np.array([cab.weight])


def contact_equilibrium(
    system: RopeSystem, x: np.ndarray, y: np.ndarray, k: np.ndarray, bilateral: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Modal amplitudes and contact forces (up on the rope) for given contact points, (T, F).

    ``k``: the law's stiffness of each contact, N/m (sprung: in series with its spring).
    ``bilateral``: every contact a spring that may pull as well (the start of a battery's Newton
    iteration, :func:`_turning`), no active set."""
    modes = system.modes
    xp, load = cabin_load(system)
    phi, phip = modes.shapes(x), modes.shapes(xp)
    free = (modes.gravity_load - load @ phip) / modes.stiffness
    # the residual compliance R joins the modal one; the cabin weight (-P up) adds its R part to the gap
    flex = (phi / modes.stiffness) @ phi.T + system.compliance(x, x, phi, phi)
    gap = y - phi @ free + system.compliance(x, xp, phi, phip) @ load
    # hold-down rollers (side -1): the mirrored law, penetration w - y, on the mirrored flexibility s G s
    side = system.towers.signs
    gap = side * gap
    if system.towers.hold_down:
        flex = flex * side[:, None] * side[None, :]
    active = np.full(len(x), True) if bilateral else gap > 0
    forces = np.zeros(len(x))
    for _ in range(2 ** len(x) + 2):
        forces[:] = 0.0
        if active.any():
            matrix = flex[np.ix_(active, active)] + np.diag(1.0 / k[active])
            forces[active] = np.linalg.solve(matrix, gap[active])
        penetration = gap - flex @ forces
        # an active contact stays while it pushes; a free one closes where its law would press
        new = np.where(active, forces > 0, presses(penetration, contact_force(k, penetration)))
        if bilateral or np.array_equal(new, active):
            return free + (phi.T @ (side * forces)) / modes.stiffness, side * forces
        active = new
    raise SolverError("static contact: the active set of the sheaves did not settle")


def point_load(system: RopeSystem, x: np.ndarray, forces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All static point forces on the rope: (points, upward forces), the contacts then the cabin."""
    xp, load = cabin_load(system)
    return np.append(x, xp), np.append(forces, -load)


def solve(system: RopeSystem) -> StaticState:
    """The static equilibrium of a system (raises ScenarioError for a rocker without one)."""
    tw = system.towers
    if tw.moving:
        return _turning(system)
    T, z, x, y, forces = _at_angles(system, np.zeros(0))
    return _finish(system, T, z, x, y, forces, 1)


def _law_stiffness(system: RopeSystem) -> np.ndarray:
    """The static law's stiffness of each contact, N/m: k_c, sprung sheaves k_c in series with their spring."""
    k = system.towers.stiffness.copy()
    for sheave, _, tw in system.towers.sprung():
        k[sheave] = k[sheave] * tw.spring_stiffness / (k[sheave] + tw.spring_stiffness)
    return k


def _at_angles(system: RopeSystem, theta: np.ndarray, bilateral: bool = False) -> tuple[np.ndarray, ...]:
    """(T, z, x, y, F) with the beams at ``theta`` (rad, beam_angles order): contacts in equilibrium, sprung
    sheaves at their deflected heights (z = -F / k_s, y their tops), every other coordinate the beams'.
    ``bilateral``: contacts that may pull (:func:`contact_equilibrium`)."""
    tw = system.towers
    z = np.zeros(tw.dofs)
    z[tw.beam_index()] = theta
    x, y, _, _ = contact_points(tw, z, np.zeros(tw.dofs))
    T, forces = contact_equilibrium(system, x, y, _law_stiffness(system), bilateral)
    for sheave, dof, part in tw.sprung():
        z[dof] = -forces[sheave] / part.spring_stiffness
        y[sheave] = y[sheave] + z[dof]
    return T, z, x, y, forces


def _moments(system: RopeSystem, z: np.ndarray, x: np.ndarray, forces: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Every beam's generalized force at rest (N m, beam_angles order): zero at a static equilibrium."""
    out, g = [], system.gravity
    slopes = system.contact_slopes(T, x, *point_load(system, x, forces))
    for part, c, dz in system.towers.slices():
        part_slopes = None if slopes is None else slopes[c]
        if part.tree is not None:
            out.append(battery.static_moments(part.tree, z[dz], forces[c], g, part_slopes))
        elif part.kind == "rocker":
            out.append(np.array([rocker_moment(part, z[dz][0], x[c], forces[c], g, part_slopes)]))
    return np.concatenate(out)


def _turning(system: RopeSystem) -> StaticState:
    """The beams' angles as the root of their moments: one angle bracketed (the rocker), more by Newton."""
    calls = count(1)

    def moments(theta: np.ndarray, bilateral: bool = False) -> np.ndarray:
        next(calls)
        T, z, x, _, forces = _at_angles(system, theta, bilateral)
        return _moments(system, z, x, forces, T)

    rockers = [p for p in system.towers.parts if p.moving]
    if len(system.towers.beam_index()) == 1:
        theta = np.array([_moment_root(lambda phi: float(moments(np.array([phi]))[0]), rockers[0].key)])
    else:
        level = np.zeros(len(system.towers.beam_index()))
        theta, converged = _newton(moments, level)
        if not converged:
            # Level beams can leave rollers without contact (hold-down rollers on one height, the rope
            # sagging away from the inner ones) and Newton then turns towards a root with rollers lifted:
            # start again from the root with every contact a spring, where every roller carries load.
            theta, _ = _newton(moments, _newton(lambda t: moments(t, bilateral=True), level)[0])
        next(calls)  # the final solve below (counted, as the battery always has)
        if not np.all(np.isfinite(theta)) or np.max(np.abs(theta)) > MAX_ROCKER_ANGLE:
            key = rockers[0].key if len(rockers) == 1 else _keys(rockers, "pivot")
            raise ScenarioError(
                f"{key}: the battery has no static equilibrium with every beam within {MAX_ROCKER_ANGLE} rad "
                f"of level (check {_keys(rockers, 'pivot')} and {_keys(rockers, 'level')})"
            )
    T, z, x, y, forces = _at_angles(system, theta)
    for part, c, _ in system.towers.slices():
        if part.moving and not (part.side * forces[c] > 0).any():
            raise ScenarioError(_off_message(part))
    _turning_stability(rockers, theta, moments)
    return _finish(system, T, z, x, y, forces, next(calls) - 1)


def _keys(parts, name: str) -> str:
    return ", ".join(f"{p.key}.{name}" for p in parts)


def _off_message(part) -> str:
    if part.tree is None:
        return (
            f"{part.key}: the rope is off both rocker sheaves, so the rocker has no stable "
            f"equilibrium (check {part.key}.pivot, {part.key}.axle_height, {part.key}.sheave_radius)"
        )
    return f"{part.key}: the rope is off every roller of the battery (check {part.key}.pivot, {part.key}.level)"


def _turning_stability(rockers, theta: np.ndarray, moments) -> None:
    """Refuse an unstable equilibrium: the rocker's dM/dphi < 0; the beams' -dQ/dtheta positive definite."""
    if len(theta) == 1 and rockers[0].tree is None:
        key, step = rockers[0].key, 1e-7
        slope = (moments(theta + step)[0] - moments(theta - step)[0]) / (2 * step)
        if not slope < 0:
            raise ScenarioError(
                f"{key}: the rocker's equilibrium at {theta[0]:.4g} rad is unstable (dM/dphi = "
                f"{slope:.3g} N m/rad >= 0; check {key}.axle_height, {key}.body_mass, {key}.pivot)"
            )
        return
    _battery_stability(-_derivative(moments, theta), _keys(rockers, "level"))


def equilibrium(system: RopeSystem) -> tuple[RopeSystem, StaticState]:
    """:func:`solve`, with the carriage's trolley at its static x and its wheels' shares of the weight.

    The vehicle's static rows (galerkin.carriage.Carriage.static_loads) give the
    towing force, hence x0 = x_d0 - s / cs, and the wheel forces from the
    wheels' heights and the rope's mean slopes there; those barely change with
    x0 and the shares (3e-4 m on the carriage scenario), so the fixed point
    settles in a few solves.
    """
    state = solve(system)
    if system.stepped_tension:
        return _stepped(system, state)
    vehicle = system.cabins[0].vehicle  # the carriage is a single cabin
    if vehicle is None:
        return system, state
    for _ in range(SETTLE_SOLVES):
        cab, nt = system.cabin, system.towers.dofs
        points = point_load(system, state.contact_x, state.forces)
        wheels = vehicle.wheels(cab.start)
        slopes = np.array([system.slope(state.T, float(xw), *points) for xw in wheels])
        gap, forces, _ = vehicle.static_loads(float(state.z[nt + 1]), float(state.z[nt + 2]), slopes)
        x0, shares = vehicle.rest - gap, (float(-forces[0] / cab.weight), float(-forces[1] / cab.weight))
        if abs(x0 - cab.start) <= SETTLE_TOL and np.allclose(shares, cab.shares, rtol=0.0, atol=SETTLE_TOL):
            return system, state
        system = dataclasses.replace(system, cabins=(dataclasses.replace(cab, start=x0, shares=shares),))
        state = solve(system)
    raise SolverError(f"static equilibrium: the carriage's trolley did not settle in {SETTLE_SOLVES} solves")


#: Static solves of the stepped tension's fixed point before it gives up, and when it has settled
#: (no piece of H changes by more than this part of S).
STEP_SOLVES = 40
STEP_RTOL = 1e-10


def tension_steps(system: RopeSystem, state: StaticState) -> TensionSteps:
    """The horizontal tension a static state's sheave forces step (galerkin.horizontal_tension "stepped").

    Across a frictionless sheave with the vertical force F (up on the rope) where the rope's slope is t
    (the mean of both sides) the rope's normal push has the horizontal part -F t, so H steps up by F t
    from left to right; H = S right of the last sheave (a counterweight there) or S the mean of both
    end pieces (fixed anchors)."""
    x = np.asarray(state.contact_x, float)
    slopes = system.contact_slopes(state.T, x, *point_load(system, x, state.forces))
    assert slopes is not None  # "stepped" needs the normal push (galerkin.settings)
    order = np.argsort(x, kind="stable")
    rise = np.concatenate([[0.0], np.cumsum((state.forces * slopes)[order])])  # H - H_0 on each piece
    start = -rise[-1] if system.stepped_tension == "counterweight" else -0.5 * rise[-1]
    tension = system.modes.tension
    return TensionSteps(breaks=x[order], values=tension + start + rise)


def _stepped(system: RopeSystem, state: StaticState) -> tuple[RopeSystem, StaticState]:
    """The static state whose own sheave forces step the tension it was solved with (the fixed point
    of :func:`tension_steps`, from the constant tension; each pass shrinks the change by about the
    steps' share of S)."""
    for _ in range(STEP_SOLVES):
        steps, old = tension_steps(system, state), system.modes.steps
        if old is not None and len(old.values) == len(steps.values):
            change = float(np.max(np.abs(steps.values - old.values)))
            if change <= STEP_RTOL * system.modes.tension:
                return system, state
        modes = system.modes.restepped(steps)
        system = dataclasses.replace(system, modes=modes, towers=system.towers.referenced(modes.reference_knots()))
        state = solve(system)
    raise SolverError(f"static equilibrium: the stepped horizontal tension did not settle in {STEP_SOLVES} solves")


def _derivative(moments, theta: np.ndarray, step: float = 1e-7) -> np.ndarray:
    """dQ/dtheta by central differences, N m/rad."""
    return np.array(
        [(moments(theta + step * e) - moments(theta - step * e)) / (2 * step) for e in np.eye(len(theta))]
    ).T


def _newton(moments, theta: np.ndarray) -> tuple[np.ndarray, bool]:
    """Newton's method from ``theta``, each step at most MAX_BATTERY_STEP per beam (the moments
    have other roots, beams turned until a roller lifts off, that an unlimited step can reach);
    the angles and whether the last step was below 1e-13 rad (a root).

    The moments are nearly linear in the angles, so the derivative (2 n solves) is kept from step
    to step and formed afresh only where a full step shrank by less than FRESH_DERIVATIVE (a line
    of three batteries: 13 beams, 18 limited steps from level; 63 solves instead of 1241).
    """
    derivative, previous = None, math.inf
    for _ in range(MAX_BATTERY_ITERATIONS):
        if derivative is None:
            derivative = _derivative(moments, theta)
        step = np.linalg.solve(derivative, moments(theta))
        size = float(np.abs(step).max())
        limited = size > MAX_BATTERY_STEP
        theta = theta - step * min(1.0, MAX_BATTERY_STEP / max(size, 1e-300))
        if size < 1e-13:
            return theta, True
        if not limited and size > FRESH_DERIVATIVE * previous:
            derivative = None
        previous = math.inf if limited else size
        if np.abs(theta).max() > MAX_ROCKER_ANGLE:
            break
    return theta, False


def _battery_stability(stiffness: np.ndarray, keys: str = "support.level") -> None:
    """Refuse an unstable battery equilibrium: the stiffness -dQ/dtheta must be positive definite."""
    lowest = float(np.linalg.eigvalsh(0.5 * (stiffness + stiffness.T)).min())
    if not lowest > 0:
        where = keys.split(", ")[0].rsplit(".", 1)[0]
        raise ScenarioError(
            f"{where}: the battery's equilibrium is unstable (lowest rotational stiffness {lowest:.3g} N m/rad; "
            f"check {keys} axle_height and mass, the pivot)"
        )


def _moment_root(moment, key: str = "support") -> float:
    """The first zero of the pivot moment, marching from phi = 0 in its direction (``key``: the tower's)."""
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
        f"{key}: the rocker has no static equilibrium within |phi| <= {MAX_ROCKER_ANGLE} rad "
        f"(the pivot moment keeps the sign of {m0:.4g} N m; check {key}.pivot, "
        f"{key}.axle_height, {key}.body_mass, {key}.sheave_mass)"
    )


def _finish(system, T, z, x, y, forces, evaluations) -> StaticState:
    """Add the oscillator coordinate, check the residual, return the state."""
    xp, load = cabin_load(system)
    residual = _residual(system, T, z, xp, load, forces)
    if not residual <= RESIDUAL_TOL:
        raise SolverError(f"static equilibrium: relative residual {residual:.3g} above {RESIDUAL_TOL:g}")
    if system.towers.hold_down:
        _check_under_rollers(system, T, x, y, forces)
    z = _cabin_coordinates(system, T, z, xp, x, forces)
    rows = np.cumsum([0] + [len(_one_load(c)[0]) for c in system.cabins])
    return StaticState(
        T=T,
        z=z,
        contact_x=x,
        contact_y=y,
        forces=forces,
        cabin_force=float(load.sum()),
        residual=residual,
        evaluations=evaluations,
        cabin_forces=np.array([load[a:b].sum() for a, b in zip(rows[:-1], rows[1:])], dtype=float),
    )


def _cabin_coordinates(system: RopeSystem, T, z, xp, x, forces) -> np.ndarray:
    """z with every cabin's own coordinates at rest appended, in cabin order (y_c; the carriage's five)."""
    if not any(c.dofs for c in system.cabins):
        return z
    w_all = system.deflection(T, xp, *point_load(system, x, forces))
    first = 0
    for cab in system.cabins:
        rows = len(_one_load(cab)[0])
        w_p, first = w_all[first : first + rows], first + rows
        if not cab.dofs:
            continue
        vehicle = cab.vehicle  # the carriage: wheels on the rope, bearing spring loaded, cabin hanging
        if vehicle is not None:
            theta = vehicle.axis_angle(w_p[0], w_p[1])
            z = np.append(z, [cab.start, *w_p, vehicle.rest_deflection(theta), 0.0])
        else:
            z = np.append(z, [w_p[0] - cab.rest_offset])
    return z


def _check_under_rollers(system: RopeSystem, T: np.ndarray, x: np.ndarray, y: np.ndarray, forces: np.ndarray) -> None:
    """Refuse a rope resting above a hold-down roller: pressed into it from below by more than half its radius
    (the penalty law cannot tell the rope on top of the roller from the rope far into it)."""
    depth = system.deflection(T, x, *point_load(system, x, forces)) - y
    radius, below = system.towers.radius, system.towers.signs < 0
    for i in np.flatnonzero(below & (depth > 0.5 * radius)):
        key = _sheave_key(system, int(i))
        raise ScenarioError(
            f"{key}.side: the rope rests above hold-down roller {i + 1} (at x = {x[i]:.4g} m it is "
            f"{depth[i]:.3g} m into it from below, more than half the radius {radius[i]:g} m; raise the roller "
            f'or use {key}.side = "above")'
        )


def _sheave_key(system: RopeSystem, sheave: int) -> str:
    """The key of the tower that carries sheave ``sheave`` (0-based, over all towers)."""
    return next(p.key for p, c, _ in system.towers.slices() if c.start <= sheave < c.stop)


def _residual(system, T, z, xp, load, solved) -> float:
    """Largest relative residual of the modal force balance and every tower's spring and moment balance.

    The contact laws are re-evaluated at the state (coordinates z, the
    corrected deflections with the solved forces' residual part).
    """
    modes, tw = system.modes, system.towers
    zeros = np.zeros(tw.dofs)
    x_now, y_now, _, _ = contact_points(tw, z[: tw.dofs], zeros)
    phi = modes.shapes(x_now)
    w = system.deflection(T, x_now, *point_load(system, x_now, solved))
    penetration = tw.signs * (y_now - w)  # mirrored for hold-down rollers
    law = contact_force(tw.stiffness, penetration)
    forces = tw.signs * np.where(presses(penetration, law), law, 0.0)
    balance = modes.gravity_load - load @ modes.shapes(xp) + forces @ phi - modes.stiffness * T
    scale = np.abs(modes.gravity_load).sum() + np.abs(load).sum() + np.abs(forces).sum()
    residual = float(np.abs(balance).max() / scale)
    slopes = system.contact_slopes(T, x_now, *point_load(system, x_now, forces))
    for part, c, dz in tw.slices():
        part_slopes = None if slopes is None else slopes[c]
        residual = max(residual, _tower_residual(system, part, z[dz], x_now[c], forces[c], scale, part_slopes))
    return residual


def _tower_residual(system, tw, z, x_now, forces, scale, slopes=None) -> float:
    """One tower's relative residual: its sprung sheaves' spring balance, its beams' moments."""
    if tw.kind == "sprung":
        return float(np.abs(tw.spring_stiffness * z + forces).max() / scale)
    if tw.tree is not None:
        reach = float(np.abs(x_now - tw.tree.pivot[0]).max())
        moments = battery.static_moments(tw.tree, z, forces, system.gravity, slopes)
        return float(np.abs(moments).max()) / (reach * scale)
    if tw.kind == "rocker":
        lever = np.abs(x_now - tw.pivot[0]).max()
        moment = rocker_moment(tw, z[0], x_now, forces, system.gravity, slopes)
        return abs(moment) / (lever * scale)
    return 0.0
