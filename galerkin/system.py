"""The assembled equations of motion: rope modes, support and cabin coordinates.

State layout (first order): y = [T (N), z (nz), T' (N), z' (nz)] with the
modal amplitudes T (m) and the coordinates z = [sprung sheave heights (m),
the rocker angle or the battery's beam angles (rad)], followed by the oscillator cabin's y_c (m)
or the carriage's (x, y1, y2, u, beta) (m, m, m, m, rad; galerkin.carriage); several cabins:
each cabin's own coordinates in cabin order (``RopeSystem.cabin_dof``).

Several cabins: the point forces are the sheave contacts, then the rows of
every cabin that is a point force and on the rope, in cabin order; a segment
of the run is given by which cabins are on the rope (``on``, one flag per
cabin: a bool means all of them).

Rope:     M T'' + C T' + K T = E_g + sum_j phi(p_j) F_j   (F_j up on the rope)
Sheaves:  see galerkin.supports;  cabin: see galerkin.cabin.

The point forces F_j (sheave contacts; the cabin's weight or suspension
spring) follow their laws at the corrected point deflections w(p_i) =
phi(p_i)^T T + sum_j R_ij F_j (galerkin.residual, galerkin.points), one
small linear system per evaluation. Contact damping acts on the rate of the
series part phi^T T' only (the rate of R F would need dF/dt, a state the
model does not carry). The inertial "mass" cabin is a point too, on the tail
with its own coordinate y_c (galerkin.cabin); only with the residual
flexibility off does it keep the plain series, through the mass matrix.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from galerkin.battery import force_gain as battery_force_gain
from galerkin.battery import slope_gain as battery_slope_gain
from galerkin.cabin import Cabin, cabins
from galerkin.modes import ModalBasis, basis
from galerkin.points import mirror, solve_forces, solve_sided
from galerkin.residual import compliance_rows, green_slopes
from galerkin.residual import deflection as residual_deflection
from galerkin.residual import slope as residual_slope
from galerkin.supports import (
    Tower,
    Towers,
    contact_points,
    rocker_levers,
    rocker_points,
    support_accelerations,
    towers,
)
from ropeway_spec.errors import ScenarioError, SolverError
from ropeway_spec.scenario import Scenario


@dataclass(frozen=True, eq=False)
class PointForces:
    """The point forces at one state (or a batch, leading axes): sheave contacts, then the cabin.

    The cabin is a point for the "force" (given weight), "oscillator"
    (suspension spring) and tail "mass" (rigid law) loads while on the rope;
    the plain-series "mass" cabin is not a point (its inertia enters through
    the mass matrix).
    """

    x: np.ndarray
    """Point x, m, shape (..., r)."""
    phi: np.ndarray
    """Mode shapes there, (..., r, N)."""
    forces: np.ndarray
    """Forces on the rope, up positive, N, (..., r)."""
    active: np.ndarray
    """Laws in force (pressing contacts, the cabin spring), (..., r)."""
    matrix: np.ndarray
    """Law matrix I + diag(k 1_active) R, (..., r, r)."""
    stiffness: np.ndarray
    """k of each law, N/m, (..., r)."""
    damping: np.ndarray
    """Contact damping of each law, N s/m (0 for the cabin), (..., r)."""
    slide: np.ndarray
    """dx/dt of each point (rocker contacts), m/s, (..., r)."""
    sign: np.ndarray | None = None
    """Hold-down rollers (support.side below): the law rows' signs of galerkin.points.mirror, (r,); None: all +1."""


@dataclass(frozen=True, eq=False)
class RopeSystem:
    """Everything the right-hand side needs, built once per scenario."""

    modes: ModalBasis
    towers: Towers
    """Every tower, left to right (one part for one tower)."""
    cabins: tuple[Cabin, ...]
    """Every cabin, in cabin order (one, load "none", without a cabin)."""
    gravity: float
    """g, m/s^2."""
    residual: bool = True
    """Residual flexibility of the truncated modes at the point forces (galerkin.residual)."""
    normal_push: bool = False
    """galerkin.roller_push = "normal": the rope pushes the beams normal to itself (galerkin.battery)."""
    stepped_tension: str = ""
    """galerkin.horizontal_tension = "stepped": rope.right_anchor, where H is anchored to S
    (galerkin.static.tension_steps); "" for the constant tension."""

    def contact_slopes(self, T: np.ndarray, x: np.ndarray, points: np.ndarray, forces: np.ndarray) -> np.ndarray | None:
        """The rope's absolute slope at the sheave contacts ``x`` (chord + dw/dx, the mean of both sides) with
        the point forces ``forces`` at ``points`` (all of them, for the residual part), 1; None for the
        vertical push (galerkin.roller_push)."""
        if not self.normal_push:
            return None
        modes = self.modes
        rows = modes.shapes(points) if self.residual else None  # once for every contact
        factors = modes.contact_factors
        if factors is None:
            chord = self.towers.chord_slope
            return np.array([chord + self.slope(T, float(xk), points, forces, None, rows) for xk in x])
        lift = modes.rise / modes.xi_span  # the reference line's slope about xi, times each sheave's dxi/dx
        return np.array(
            [lift * f + self.slope(T, float(xk), points, forces, float(f), rows) for xk, f in zip(x, factors)]
        )

    def slide_slopes(self, x: np.ndarray) -> np.ndarray:
        """The shapes' slopes at the points x (..., r): the sheave contacts first, which take their own step
        factors with a stepped tension (the points after them, the cabins, do not slide: any factor), 1/m."""
        modes = self.modes
        if modes.contact_factors is None:
            return modes.slopes(x)
        factors = np.ones(np.shape(x))
        factors[..., : self.towers.sheaves] = modes.contact_factors
        return modes.slopes(x, factors)

    def _contact_slopes(self, T: np.ndarray, pf: PointForces) -> np.ndarray | None:
        """:meth:`contact_slopes` at the sheave contacts of the point forces ``pf``."""
        return self.contact_slopes(T, pf.x[: self.towers.sheaves], pf.x, pf.forces)

    @property
    def tower(self) -> Tower:
        """The one tower (the modal integrator's); ScenarioError naming galerkin.solver with several."""
        return self.towers.only

    @property
    def cabin(self) -> Cabin:
        """The one cabin (code that handles one cabin: the modal integrator, the carriage, the plain mass)."""
        if len(self.cabins) != 1:
            raise ScenarioError(
                f"cabin: this part of the Galerkin model handles one cabin, the scenario has {len(self.cabins)}"
            )
        return self.cabins[0]

    @property
    def n(self) -> int:
        """Number of modes N."""
        return len(self.modes.k)

    @property
    def nz(self) -> int:
        """Number of support and cabin coordinates."""
        return self.towers.dofs + sum(c.dofs for c in self.cabins)

    def cabin_dof(self, index: int) -> int:
        """Index into z of cabin ``index``'s first own coordinate (0-based cabin)."""
        return self.towers.dofs + sum(c.dofs for c in self.cabins[:index])

    def on_flags(self, on: bool | tuple[bool, ...]) -> tuple[bool, ...]:
        """One on-the-rope flag per cabin (a bool: the same for every cabin)."""
        return tuple(on) if isinstance(on, tuple) else (bool(on),) * len(self.cabins)

    def on_at(self, t: float) -> tuple[bool, ...]:
        """Which cabins load the rope at time t (s)."""
        return tuple(c.on_rope(t) for c in self.cabins)

    def cabin_rows(self, points: tuple[bool, ...]) -> list[int]:
        """The point-force row of each cabin's first point among points with the cabins of ``points`` (-1 for
        a cabin that is no point there)."""
        rows, row = [], self.towers.sheaves
        for cab, point in zip(self.cabins, points):
            rows.append(row if point else -1)
            row += cab.rows if point else 0
        return rows

    def split(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(T, z, T', z') views of a state vector (or of the last axis of an array)."""
        n, m = self.n, self.n + self.nz
        return y[..., :n], y[..., n:m], y[..., m : m + n], y[..., m + n :]

    def compliance(self, xa, xb, rows_a, rows_b) -> np.ndarray:
        """R between point sets (zero for the plain series), m/N, shape (..., na, nb)."""
        if self.residual:
            return compliance_rows(xa, xb, rows_a, rows_b, self.modes)
        return np.zeros((*rows_a.shape[:-1], rows_b.shape[-2]))

    def chord(self, x):
        """Height of the chord (h/L) x at x, m: added to w (about the chord) for every output (with a stepped
        tension the reference line, galerkin.modes.ModalBasis.reference_knots)."""
        if self.modes.steps is None:
            return self.towers.chord_slope * np.asarray(x, dtype=float)
        return np.interp(np.asarray(x, dtype=float), *self.modes.reference_knots())

    def deflection(
        self, T: np.ndarray, x: np.ndarray, points: np.ndarray, forces: np.ndarray, point_rows: np.ndarray | None = None
    ) -> np.ndarray:
        """w at fixed x with the residual part of the point forces, m (see galerkin.residual.deflection)."""
        if self.residual:
            return residual_deflection(self.modes, T, x, points, forces, point_rows)
        return self.modes.deflection(T, x)

    def slope(
        self, T: np.ndarray, x: float, points: np.ndarray, forces: np.ndarray, factor=None, point_rows=None
    ) -> float:
        """dw/dx at x with the point forces' residual part (mean of both sides at a kink), 1; ``factor``:
        dxi/dx to take (a sheave's step factor), else the position's; ``point_rows``: modes.shapes(points)
        if the caller has them.

        The tail mass starts with the vertical speed v dw/dx of the rope point under it.
        """
        if self.residual:
            return residual_slope(self.modes, T, x, points, forces, point_rows, factor=factor)
        return float(self.modes.slopes(np.array([x]), None if factor is None else np.array([factor]))[0] @ T)

    def point_deflection(self, T, x, rows, pf: PointForces) -> np.ndarray:
        """w at one moving point per state (x (...,), rows (..., N)) with the point forces' residual part, m."""
        w = np.einsum("...n,...n->...", rows, T)
        R = self.compliance(np.asarray(x)[..., None], pf.x, rows[..., None, :], pf.phi)[..., 0, :]
        return w + np.einsum("...j,...j->...", R, pf.forces)

    def _cabin_law(self, cab: Cabin) -> tuple[float, bool, float, float]:
        """A cabin row's k, given, given force and own-force coefficient (galerkin.points)."""
        if cab.load == "oscillator":
            return cab.stiffness, False, 0.0, 1.0
        if cab.sprung or cab.vehicle is not None:  # a mass on the tail: rigid law R F = y_c - w_N
            return 1.0, False, 0.0, 0.0
        return 0.0, True, -cab.weight, 1.0

    def _laws(self, points: tuple[bool, ...], held: tuple[bool, ...] | None = None) -> tuple[np.ndarray, ...]:
        """Constant law data of one state: k, c, unilateral, given, force, own (see galerkin.points).

        ``points``: per cabin, whether its rows are among the points; ``held``: per cabin, False where a
        tail mass sits on an anchor (R = 0 there: no rope between it and the support, its force goes to
        the anchor).
        """
        tw, nc = self.towers, self.towers.sheaves
        held = held if held is not None else (True,) * len(self.cabins)
        k, c = [tw.stiffness], [tw.damping]
        unilateral, given, force, own = [True] * nc, [False] * nc, [0.0] * nc, [1.0] * nc
        for cab, point, hold in zip(self.cabins, points, held):
            if not point:
                continue
            kc, given_c, force_c, own_c = self._cabin_law(cab) if hold else (0.0, True, 0.0, 1.0)
            extra = cab.rows
            k.append(np.full(extra, kc, dtype=float))
            c.append(np.zeros(extra))
            unilateral += [False] * extra
            given += [given_c] * extra
            force += [force_c] * extra
            own += [own_c] * extra
        return (
            np.concatenate(k),
            np.concatenate(c),
            np.array(unilateral, dtype=bool),
            np.array(given, dtype=bool),
            np.array(force, dtype=float),
            np.array(own, dtype=float),
        )

    def on_anchor(self, xp, index: int = 0) -> np.ndarray:
        """True where the tail mass of cabin ``index`` at x_p sits on an anchor (x_p at 0 or L), elementwise."""
        cab = self.cabins[index]
        xp, rigid = np.asarray(xp, float), cab.sprung and cab.load == "mass"
        return rigid & ((xp <= 0.0) | (xp >= cab.span))

    def cabin_point(self, t, z, index: int = 0) -> tuple:
        """(x, y) of cabin ``index``'s points at time(s) t and coordinates z (..., nz), shapes (..., rows):
        the carriage's wheels, else x_p(t) with y_c (sprung) or 0, m."""
        cab, nt = self.cabins[index], self.cabin_dof(index)
        if cab.vehicle is not None:
            return cab.vehicle.wheels(z[..., nt]), z[..., nt + 1 : nt + 3]
        xp = np.minimum(cab.start + cab.speed * np.asarray(t, float), cab.span)
        return xp[..., None], (z[..., nt] if cab.sprung else 0.0 * xp)[..., None]

    def point_one(self, t: float, T, z, V, zd, laws, points: tuple[bool, ...]) -> PointForces:
        """:meth:`points` at one state with the cabins of ``points`` on the rope (the right-hand side's lean path)."""
        tw, modes = self.towers, self.modes
        nt = tw.dofs
        x, y, xdot, ydot = contact_points(tw, z[:nt], zd[:nt])
        if any(points):
            at = [self.cabin_point(t, z, i) if point else None for i, point in enumerate(points)]
            xp = np.concatenate([a[0] for a in at if a is not None])
            x = np.concatenate((x, xp))
            y = np.concatenate((y, *[a[1] for a in at if a is not None]))
            still = np.zeros(len(xp))
            xdot, ydot = np.concatenate((xdot, still)), np.concatenate((ydot, still))
            anchored = [a is not None and bool(np.any(self.on_anchor(a[0], i))) for i, a in enumerate(at)]
            if any(anchored):
                laws = self._laws(points, held=tuple(not a for a in anchored))
        phi = modes.shapes(x)
        k, c, unilateral, given, force, own = laws
        damping = 0.0 * k
        if tw.damped:
            rate = phi @ V
            if tw.moving:
                rate = rate + (self.slide_slopes(x) @ T) * xdot
            damping = c * (ydot - rate)
        R = self.compliance(x, x, phi, phi)
        if tw.hold_down:  # hold-down rollers: the mirrored laws
            sign = mirror(tw.signs, tw.sheaves, len(x))
            F, active, A = solve_sided(sign, R, y - phi @ T, k, damping, unilateral, given, force, own)
            return PointForces(
                x=x, phi=phi, forces=F, active=active, matrix=A, stiffness=k, damping=c, slide=xdot, sign=sign
            )
        F, active, A = solve_forces(R, y - phi @ T, k, damping, unilateral, given, force, own)
        return PointForces(x=x, phi=phi, forces=F, active=active, matrix=A, stiffness=k, damping=c, slide=xdot)

    def included(self, on) -> tuple[bool, ...]:
        """Per cabin, whether its rows are among the batch points of :meth:`points` (``on``: (..., cabins))."""
        on = np.asarray(on, bool)
        return tuple(bool(c.point and np.any(on[..., i])) for i, c in enumerate(self.cabins))

    def points(self, t, T, z, V, zd, on) -> PointForces:
        """Point forces at a state (or a batch of states, times t and cabin-on flags ``on``, (..., cabins))."""
        tw, modes = self.towers, self.modes
        nt, lead = tw.dofs, T.shape[:-1]
        x, y, xdot, ydot = (
            np.broadcast_to(a, (*lead, tw.sheaves)) for a in contact_points(tw, z[..., :nt], zd[..., :nt])
        )
        ones = np.ones((*lead, tw.sheaves))
        k, c, unilateral = tw.stiffness * ones, tw.damping * ones, ones > 0
        given, force, own = ~unilateral, 0.0 * ones, ones
        on = np.asarray(on, bool)
        for i, cab in enumerate(self.cabins):
            if not (cab.point and np.any(on[..., i])):
                continue
            xp, yp = (np.broadcast_to(a, (*lead, cab.rows)) for a in self.cabin_point(t, z, i))
            kc, given_c, force_c, own_c = self._cabin_law(cab)
            law = np.broadcast_to(on[..., i], lead)[..., None] & ~self.on_anchor(xp, i)  # the cabin rows in force
            x = np.concatenate([x, xp], axis=-1)
            y = np.concatenate([y, np.where(law, yp, 0.0)], axis=-1)
            xdot, ydot = (np.concatenate([a, 0.0 * law], axis=-1) for a in (xdot, ydot))
            k = np.concatenate([k, np.where(law, kc, 0.0)], axis=-1)
            c = np.concatenate([c, 0.0 * law], axis=-1)
            unilateral = np.concatenate([unilateral, law & False], axis=-1)
            given = np.concatenate([given, ~law | given_c], axis=-1)
            force = np.concatenate([force, np.where(law, force_c, 0.0)], axis=-1)
            own = np.concatenate([own, np.where(law, own_c, 1.0)], axis=-1)
        phi = modes.shapes(x)
        rate = 0.0 * xdot  # only contact damping needs the penetration rate
        if tw.damped:
            rate = np.einsum("...jn,...n->...j", phi, V)
            if tw.moving:  # the contact point slides along the rope
                rate = rate + np.einsum("...jn,...n->...j", self.slide_slopes(x), T) * xdot
        gap = y - np.einsum("...jn,...n->...j", phi, T)
        R = self.compliance(x, x, phi, phi)
        if tw.hold_down:  # hold-down rollers: the mirrored laws
            sign = mirror(tw.signs, tw.sheaves, x.shape[-1])
            F, active, A = solve_sided(sign, R, gap, k, c * (ydot - rate), unilateral, given, force, own)
        else:
            F, active, A = solve_forces(R, gap, k, c * (ydot - rate), unilateral, given, force, own)
        return PointForces(x=x, phi=phi, forces=F, active=active, matrix=A, stiffness=k, damping=c, slide=xdot)

    def _plain_mass(self, on: tuple[bool, ...]) -> Cabin | None:
        """The plain-series "mass" cabin on the rope (inertia through the mass matrix; one cabin only)."""
        plain = [c for c, o in zip(self.cabins, on) if o and c.load == "mass" and not c.sprung]
        if len(plain) > 1:
            raise ScenarioError(
                "galerkin.residual_flexibility: the plain series carries one inertial mass cabin; several need "
                "the residual flexibility (true)"
            )
        return plain[0] if plain else None

    def rhs(self, on_rope: bool | tuple[bool, ...]):
        """f(t, y) of one segment: with the cabins on the rope (``on_rope``: per cabin, or a bool for all)."""
        modes, g = self.modes, self.gravity
        nt, nc = self.towers.dofs, self.towers.sheaves
        on = self.on_flags(on_rope)
        points = tuple(o and c.point for c, o in zip(self.cabins, on))
        laws = self._laws(points)
        rows = self.cabin_rows(points)
        sprung = [(i, c) for i, c in enumerate(self.cabins) if points[i] and c.sprung]
        plain = self._plain_mass(on)
        vehicle = any(c.vehicle is not None for c in self.cabins)

        def f(t: float, y: np.ndarray) -> np.ndarray:
            T, z, V, zd = self.split(y)
            pf = self.point_one(t, T, z, V, zd, laws, points)
            q = modes.gravity_load - modes.stiffness * T - modes.damping_forces(V) + pf.forces @ pf.phi
            z_acc = np.zeros(self.nz)
            slopes = self._contact_slopes(T, pf)
            z_acc[:nt] = support_accelerations(self.towers, z[:nt], pf.x[:nc], pf.forces[:nc], g, zd[:nt], slopes)
            for i, cab in sprung:
                z_acc[self.cabin_dof(i)] = -pf.forces[rows[i]] / cab.mass - g
            if vehicle:
                z_acc[nt:] = self._vehicle_acceleration(t, T, z[nt:], zd[nt:], pf)
            if plain is not None:
                xp = plain.position(t)
                return np.concatenate([V, zd, self._mass_acceleration(q, xp, modes.shapes(xp), T, V, plain), z_acc])
            return np.concatenate([V, zd, modes.accelerations(q), z_acc])

        parked = [self.cabin_dof(i) for i, c in enumerate(self.cabins) if c.sprung and not on[i]]
        size = self.n + self.nz

        def frozen(t: float, y: np.ndarray) -> np.ndarray:
            out = f(t, y)
            for dof in parked:  # a cabin that has left: its coordinate stays put
                out[self.n + dof] = out[size + self.n + dof] = 0.0
            return out

        return frozen if parked else f

    def _vehicle_acceleration(self, t: float, T, q, qd, pf: PointForces) -> np.ndarray:
        """The carriage's q'' with the wheels' forces and the rope's mean slopes there (galerkin.carriage)."""
        vehicle, nc = self.cabin.vehicle, self.towers.sheaves
        assert vehicle is not None, "only the carriage has a vehicle"
        wheels = pf.x[nc : nc + 2]
        if not (0.0 < wheels[0] and wheels[1] < self.cabin.span):  # no rope (no tail) between a wheel and an anchor
            raise SolverError(f"carriage: a wheel reached an anchor at t = {t:.6g} s (trolley x = {q[0]:.6g} m)")
        modes = self.modes
        # the mean slopes at the wheels, galerkin.residual.slope written out for the hot loop
        folded = T - (pf.forces @ pf.phi) * modes.inverse_string_stiffness
        slopes = (modes.k * np.cos(np.outer(wheels, modes.k))) @ folded
        slopes += green_slopes(modes, wheels[:, None], pf.x) @ pf.forces  # (wheel, point) by broadcasting
        return vehicle.accelerations(t, q, qd, pf.forces[nc : nc + 2], slopes)

    def _mass_acceleration(self, q, xp, phip, T, V, cab: Cabin) -> np.ndarray:
        """T'' of the moving-mass model (plain series, cabin ``cab``) by Sherman-Morrison on M + m phi phi^T."""
        modes = self.modes
        v = cab.speed
        convective = 2 * v * (modes.slopes(xp) @ V) + v**2 * (modes.curvatures(xp) @ T)
        q = q - cab.mass * (self.gravity + convective) * phip
        u = phip / modes.mass
        return q / modes.mass - u * (cab.mass * (u @ q) / (1.0 + cab.mass * (u @ phip)))

    def jacobian(self, on_rope: bool | tuple[bool, ...]):
        """J(t, y) = df/dy: the modal columns analytically, the few z columns by differences.

        The kinematic rows (T, z)' = (T', z') are exactly [0, I] (galerkin.block_bdf
        relies on it): only the acceleration rows of a z column are differenced.
        """
        f = self.rhs(on_rope)
        n, nz = self.n, self.nz
        m, size = n + nz, 2 * (n + nz)

        def jac(t: float, y: np.ndarray) -> np.ndarray:
            J = np.zeros((size, size))
            J[: n + nz, n + nz :] = np.eye(n + nz)
            self._modal_columns(J, t, y, on_rope)
            f0 = f(t, y)
            for col in [*range(n, n + nz), *range(2 * n + nz, size)]:
                step = 1e-7 * max(1.0, abs(y[col]))
                shifted = y.copy()
                shifted[col] += step
                J[m:, col] = (f(t, shifted)[m:] - f0[m:]) / step
            return J

        return jac

    def _modal_columns(self, J: np.ndarray, t: float, y: np.ndarray, on_rope: bool | tuple[bool, ...]) -> None:
        """Fill d(accelerations)/d(T, T') for the rope and coordinate rows.

        On the active laws dF = A^-1 d(rhs) with the law matrix A of
        galerkin.points; R depends on the point positions only (z columns).
        """
        modes, n, nz, nt = self.modes, self.n, self.nz, self.towers.dofs
        T, z, V, zd = self.split(y)
        flags = self.on_flags(on_rope)
        points = tuple(o and c.point for c, o in zip(self.cabins, flags))
        plain = self._plain_mass(flags)
        pf = self.point_one(t, T, z, V, zd, self._laws(points), points)
        on = pf.active[:, None].astype(float)
        d_rhs_T = -on * pf.stiffness[:, None] * pf.phi
        d_rhs_V = -on * pf.damping[:, None] * pf.phi
        if self.towers.moving:
            d_rhs_T = d_rhs_T - on * (pf.damping * pf.slide)[:, None] * self.slide_slopes(pf.x)
        if pf.sign is not None:  # the mirrored laws of hold-down rollers (galerkin.points.solve_sided)
            d_rhs_T, d_rhs_V = pf.sign[:, None] * d_rhs_T, pf.sign[:, None] * d_rhs_V
        dF_dT, dF_dV = np.linalg.solve(pf.matrix, d_rhs_T), np.linalg.solve(pf.matrix, d_rhs_V)
        if pf.sign is not None:
            dF_dT, dF_dV = pf.sign[:, None] * dF_dT, pf.sign[:, None] * dF_dV
        dQ_dT = np.diag(-modes.stiffness) + pf.phi.T @ dF_dT
        dQ_dV = -modes.damping_block() + pf.phi.T @ dF_dV
        rows = slice(n + nz, 2 * n + nz)  # rope acceleration rows
        zrows = 2 * n + nz
        slopes = self._contact_slopes(T, pf)
        push = None if slopes is None else (slopes, *self._slope_columns(pf, dF_dT, dF_dV))
        for tw, c, dz in self.towers.slices():  # each tower's coordinate rows through its contacts' forces
            part = None if push is None else tuple(a[c] for a in push)
            self._tower_columns(J, tw, c, slice(zrows + dz.start, zrows + dz.stop), z[dz], pf, dF_dT, dF_dV, part)
        for i, (cab, row) in enumerate(zip(self.cabins, self.cabin_rows(points))):
            if points[i] and cab.sprung:
                J[zrows + self.cabin_dof(i), :n] = -dF_dT[row] / cab.mass
                J[zrows + self.cabin_dof(i), n + nz : 2 * n + nz] = -dF_dV[row] / cab.mass
        if any(c.vehicle is not None for c in self.cabins):
            vehicle_rows = slice(zrows + nt, zrows + nt + 5)
            J[vehicle_rows, :n], J[vehicle_rows, n + nz : 2 * n + nz] = self._vehicle_columns(T, z, pf, dF_dT, dF_dV)
        if plain is not None:
            v, m = plain.speed, plain.mass
            xp = plain.position(t)
            phip = modes.shapes(xp)
            dQ_dT -= m * v**2 * np.outer(phip, modes.curvatures(xp))
            dQ_dV -= 2 * m * v * np.outer(phip, modes.slopes(xp))
            inverse = self._inverse_mass(phip, m)
            J[rows, :n], J[rows, n + nz : 2 * n + nz] = inverse @ dQ_dT, inverse @ dQ_dV
            return
        J[rows, :n] = modes.accelerations(dQ_dT.T).T
        J[rows, n + nz : 2 * n + nz] = modes.accelerations(dQ_dV.T).T

    def _slope_columns(self, pf: PointForces, dF_dT, dF_dV) -> tuple[np.ndarray, np.ndarray]:
        """d(rope slope at each contact)/d(T, T') (nc, N) each: phi'(x_k) dT plus, with the residual part,
        (dG/dx - phi'(x_k)^T diag(1/K) phi_j) dF_j (as the carriage's wheels, :meth:`_vehicle_columns`)."""
        nc = self.towers.sheaves
        rows, per_force = self._slope_gradient(pf, pf.x[:nc], self.modes.contact_factors)
        if not self.residual:
            return rows, np.zeros_like(rows)
        return rows + per_force @ dF_dT, per_force @ dF_dV

    def _slope_gradient(self, pf: PointForces, x: np.ndarray, factors=None) -> tuple[np.ndarray, np.ndarray]:
        """(phi'(x_k) (k, N), d sigma_k / dF_j (k, points)) of the mean slopes sigma at the points ``x`` with the
        residual part: dG(x_k, p_j)/dx - phi'(x_k)^T diag(1/K) phi_j (galerkin.residual.slope); ``factors``:
        the sheaves' dxi/dx (their step factors) where x are the contacts."""
        modes = self.modes
        rows = modes.slopes(x, factors)
        column = None if factors is None else np.asarray(factors)[:, None]
        per_force = green_slopes(modes, x[:, None], pf.x[None, :], column)
        per_force = per_force - rows @ (pf.phi * modes.inverse_string_stiffness).T
        return rows, per_force

    def _tower_columns(self, J, tw: Tower, c: slice, rows: slice, z, pf: PointForces, dF_dT, dF_dV, push=None) -> None:
        """d(tower coordinate accelerations)/d(T, T') on the rows ``rows`` of one tower (sheaves ``c``;
        ``push``: the rope's slopes at its contacts and their (T, T') derivatives for the normal push)."""
        n, nz = self.n, self.nz
        x, slopes = pf.x, None if push is None else push[0]
        if tw.kind == "sprung":
            J[rows, :n] = -dF_dT[c] / tw.sheave_mass
            J[rows, n + nz : 2 * n + nz] = -dF_dV[c] / tw.sheave_mass
        elif tw.tree is not None:
            gain = battery_force_gain(tw.tree, z, slopes)
            J[rows, :n] = gain @ dF_dT[c]
            J[rows, n + nz : 2 * n + nz] = gain @ dF_dV[c]
            if push is not None:  # the levers turn with the slopes: G = G_y - t G_x
                turn = battery_slope_gain(tw.tree, z, pf.forces[c])
                J[rows, :n] += turn @ push[1]
                J[rows, n + nz : 2 * n + nz] += turn @ push[2]
        elif tw.kind == "rocker":
            lever = rocker_levers(tw, z[0], x[c], slopes) / tw.inertia
            J[rows.start, :n] = lever @ dF_dT[c]
            J[rows.start, n + nz : 2 * n + nz] = lever @ dF_dV[c]
            if push is not None:  # d/dt of -(y - y_p) t F
                turn = -(rocker_points(tw, z[0])[1] - tw.pivot[1]) * pf.forces[c] / tw.inertia
                J[rows.start, :n] += turn @ push[1]
                J[rows.start, n + nz : 2 * n + nz] += turn @ push[2]

    def _vehicle_columns(self, T, z, pf: PointForces, dF_dT, dF_dV) -> tuple[np.ndarray, np.ndarray]:
        """d(carriage q'')/d(T, T'): through the wheels' forces F_k and the mean slopes sigma_k there.

        sigma_k = phi'(x_k)^T (T - sum_j F_j phi_j / K_j) + sum_j F_j dG(x_k, p_j)/dx
        (galerkin.residual.slope), so dsigma_k = phi'(x_k) dT + (dG/dx - phi'(x_k)^T
        diag(1/K) phi_j) dF_j; Q_x gains sum_k (sigma_k dF_k + F_k dsigma_k), Q_yk loses dF_k.
        The wheels' positions and the axis are z's (their columns go by differences).
        """
        modes, vehicle, nt, nc = self.modes, self.cabin.vehicle, self.towers.dofs, self.towers.sheaves
        assert vehicle is not None, "only the carriage has a vehicle"
        inverse = np.linalg.inv(vehicle.mass_matrix(z[nt : nt + 5]))
        dQ_dT, dQ_dV = np.zeros((5, self.n)), np.zeros((5, self.n))
        wheels = pf.x[nc : nc + 2]
        slope_rows, per_forces = self._slope_gradient(pf, wheels)
        for k, xw in enumerate(wheels):
            row, slope_row, per_force = nc + k, slope_rows[k], per_forces[k]
            sigma = residual_slope(modes, T, xw, pf.x, pf.forces, pf.phi)
            for dQ, dF, d_sigma in ((dQ_dT, dF_dT, slope_row + per_force @ dF_dT), (dQ_dV, dF_dV, per_force @ dF_dV)):
                dQ[0] += sigma * dF[row] + pf.forces[row] * d_sigma
                dQ[1 + k] -= dF[row]
        return inverse @ dQ_dT, inverse @ dQ_dV

    def _inverse_mass(self, phip: np.ndarray, m: float) -> np.ndarray:
        """(M + m phi phi^T)^-1 (m: the plain mass, kg), dense N x N."""
        u = phip / self.modes.mass
        return np.diag(1.0 / self.modes.mass) - m * np.outer(u, u) / (1.0 + m * (u @ phip))


def build(scenario: Scenario) -> RopeSystem:
    """The equations of motion of a scenario."""
    return RopeSystem(
        modes=basis(scenario),
        towers=towers(scenario),
        cabins=cabins(scenario),
        gravity=scenario.simulation.gravity,
        residual=scenario.galerkin.residual_flexibility,
        normal_push=scenario.galerkin.roller_push == "normal",
        stepped_tension=scenario.rope.right_anchor if scenario.galerkin.horizontal_tension == "stepped" else "",
    )
