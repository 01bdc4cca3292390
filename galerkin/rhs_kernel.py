"""The compiled right-hand side of the solve_ivp methods: RopeSystem.rhs in one Numba function.

The same equations as galerkin.system.RopeSystem.rhs (the reference, numpy)
written as loops, so that an evaluation costs tens of microseconds instead of
a millisecond of small numpy calls: towers of every kind (fixed, sprung,
rocker, battery trees; sheaves under or over the rope), several towers and
cabins ("force", "oscillator", the tail "mass"), residual flexibility on or
off, contact damping and either roller push. The plain-series inertial mass
and the carriage keep the numpy right-hand side (:func:`supported`). An
evaluation whose active set the iteration does not settle in MAX_SWEEPS, or
whose law matrix is singular, is handed back to the numpy one (which
enumerates the sets and raises the model's errors).

Differences from the reference are rounding only: sums in another order, and
the mode shapes sin(k_n x), cos(k_n x) from the rotation recurrence
re-anchored every ANCHOR modes (1e-14 relative). The machine code is cached
on disk (``cache=True``): a later process loads it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from galerkin.modes import ANCHOR  # the re-anchoring of the shape recurrence, as in ModalBasis.shapes
from galerkin.system import RopeSystem

#: Active-set iterations before the evaluation goes to the numpy path (galerkin.points: 4).
MAX_SWEEPS = 4
#: Tower kinds as the kernel numbers them.
KINDS = {"none": 0, "fixed": 0, "sprung": 1, "rocker": 2, "battery": 3}
#: Cabin loads as the kernel numbers them: a given weight, the suspension spring, the tail mass.
LOADS = {"force": 0, "oscillator": 1, "mass": 2}


class Packed(NamedTuple):
    """A RopeSystem flattened into numbers and arrays (per contact, per tower, per cabin)."""

    n: int
    nz: int
    nc: int
    span: float
    tension: float
    chord: float
    gravity: float
    residual: bool
    normal: bool
    damped: bool
    moving: bool
    k: np.ndarray
    mass: np.ndarray
    stiff: np.ndarray
    damp: np.ndarray
    gload: np.ndarray
    inv_k: np.ndarray
    """(N,) modal data (galerkin.modes), the string's modal compliances 1/K_n."""
    c_sign: np.ndarray
    c_stiff: np.ndarray
    c_damp: np.ndarray
    c_x: np.ndarray
    c_y: np.ndarray
    """(nc,) contact data: side, k_c, c_c, and x, y (fixed, sprung: the contact; rocker: frame point), m."""
    t_kind: np.ndarray
    t_c0: np.ndarray
    t_c1: np.ndarray
    t_z0: np.ndarray
    t_px: np.ndarray
    t_py: np.ndarray
    t_mass: np.ndarray
    t_spring: np.ndarray
    t_axle: np.ndarray
    t_inertia: np.ndarray
    t_pdamp: np.ndarray
    """(towers,) kind (KINDS), contacts [c0, c1), first coordinate, pivot, sheave or rocker mass, k_s, d, J, c_p."""
    b_count: np.ndarray
    b_bodies: np.ndarray
    b_cpath: np.ndarray
    b_bpath: np.ndarray
    b_bmass: np.ndarray
    b_inertia: np.ndarray
    b_damp: np.ndarray
    b_parent: np.ndarray
    """Battery trees padded to the largest (towers, ...): beams, bodies, galerkin.battery.Tree's arrays."""
    k_load: np.ndarray
    k_mass: np.ndarray
    k_start: np.ndarray
    k_speed: np.ndarray
    k_stiff: np.ndarray
    k_weight: np.ndarray
    k_dof: np.ndarray
    """(cabins,) load (LOADS), m, start, speed, k, m g, index of y_c in z (-1: none)."""
    stepped: bool
    """A stepped horizontal tension (galerkin.modes.TensionSteps): the modes about xi."""
    gspan: float
    """xi(L), the Green's function's length, m (L with a constant tension)."""
    xi_x: np.ndarray
    xi_v: np.ndarray
    ref_y: np.ndarray
    """Knots (x, xi(x), the reference line's height), m (galerkin.modes.ModalBasis.xi_knots, reference_knots)."""
    c_factor: np.ndarray
    """(nc,) each contact's step factor dxi/dx (TensionSteps.step_factors; ones with a constant tension)."""
    inv_mass: np.ndarray
    """(N, N) M^-1 with a stepped tension, 1/kg ((1, 1) unused otherwise)."""
    damp_ratio: float
    """c / mu, 1/s (C = (c / mu) M with a stepped tension)."""


def supported(system: RopeSystem) -> bool:
    """Whether the kernel carries this system (not the plain-series mass, not the carriage)."""
    return all(c.vehicle is None and (c.load != "mass" or c.tail) for c in system.cabins if c.present)


def _trees(system: RopeSystem) -> dict[str, Any]:
    """The battery trees' arrays padded to the largest tree (zeros for the other towers)."""
    parts = system.towers.parts
    trees = [p.tree for p in parts]
    nb = max([t.beams for t in trees if t is not None], default=1)
    nr = max([t.rollers for t in trees if t is not None], default=1)
    nbod = max([len(t.body_mass) for t in trees if t is not None], default=1)
    out = {
        "b_count": np.zeros(len(parts), np.int64),
        "b_bodies": np.zeros(len(parts), np.int64),
        "b_cpath": np.zeros((len(parts), 2, nr, nb)),
        "b_bpath": np.zeros((len(parts), 2, nbod, nb)),
        "b_bmass": np.zeros((len(parts), nbod)),
        "b_inertia": np.zeros((len(parts), nb)),
        "b_damp": np.zeros((len(parts), nb)),
        "b_parent": np.full((len(parts), nb), -1, np.int64),
    }
    for i, t in enumerate(trees):
        if t is None:
            continue
        out["b_count"][i], out["b_bodies"][i] = t.beams, len(t.body_mass)
        out["b_cpath"][i, :, : t.rollers, : t.beams] = t.contact_path
        out["b_bpath"][i, :, : len(t.body_mass), : t.beams] = t.body_path
        out["b_bmass"][i, : len(t.body_mass)] = t.body_mass
        out["b_inertia"][i, : t.beams], out["b_damp"][i, : t.beams] = t.inertia, t.damping
        out["b_parent"][i, : t.beams] = t.parent
    return out


def _contacts(system: RopeSystem) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) per contact: fixed and sprung contact points, rocker frame points (zeros on a tree), m."""
    xs, ys = [np.zeros(0)], [np.zeros(0)]
    for p in system.towers.parts:
        if p.kind == "rocker":
            x, y = p.frame_points[:, 0], p.frame_points[:, 1]
        elif p.tree is None:
            x, y = p.sheave_x, p.sheave_top
        else:
            x, y = np.zeros(p.sheaves), np.zeros(p.sheaves)
        xs.append(x)
        ys.append(y)
    return np.concatenate(xs).astype(float), np.concatenate(ys).astype(float)


def _pivot(tower) -> tuple[float, float]:
    """A rocker's or a battery's pivot [x, y], m ((0, 0) for the other kinds)."""
    return tower.tree.pivot if tower.tree is not None else tower.pivot


def _stepped(system: RopeSystem) -> dict[str, Any]:
    """The stepped tension's fields of Packed (neutral values with a constant tension)."""
    modes, nc = system.modes, system.towers.sheaves
    if modes.steps is None:
        knots = np.array([0.0, modes.span])
        return {
            "stepped": False,
            "gspan": modes.span,
            "xi_x": knots,
            "xi_v": knots.copy(),
            "ref_y": knots * system.towers.chord_slope,
            "c_factor": np.ones(nc),
            "inv_mass": np.zeros((1, 1)),
            "damp_ratio": 0.0,
        }
    kx, kv = modes.xi_knots
    assert modes.inverse_mass is not None
    return {
        "stepped": True,
        "gspan": modes.xi_span,
        "xi_x": np.asarray(kx, float),
        "xi_v": np.asarray(kv, float),
        "ref_y": np.asarray(modes.reference_knots()[1], float),
        "c_factor": np.asarray(modes.contact_factors, float),
        "inv_mass": np.ascontiguousarray(modes.inverse_mass),
        "damp_ratio": float(modes.damping_ratio),
    }


def pack(system: RopeSystem) -> Packed:
    """The kernel's data of a system (built once per run)."""
    modes, tw = system.modes, system.towers
    slices = tw.slices()
    x, y = _contacts(system)
    cabs = system.cabins
    return Packed(
        n=system.n,
        nz=system.nz,
        nc=tw.sheaves,
        span=modes.span,
        tension=modes.tension,
        chord=tw.chord_slope,
        gravity=system.gravity,
        residual=system.residual,
        normal=system.normal_push,
        damped=tw.damped,
        moving=tw.moving,
        k=modes.k,
        mass=modes.mass,
        stiff=modes.stiffness,
        damp=modes.damping,
        gload=modes.gravity_load,
        inv_k=np.asarray(modes.inverse_string_stiffness, float),
        c_sign=np.asarray(tw.signs, float),
        c_stiff=np.asarray(tw.stiffness, float),
        c_damp=np.asarray(tw.damping, float),
        c_x=x,
        c_y=y,
        t_kind=np.array([KINDS[p.kind] for p, _, _ in slices], np.int64),
        t_c0=np.array([c.start for _, c, _ in slices], np.int64),
        t_c1=np.array([c.stop for _, c, _ in slices], np.int64),
        t_z0=np.array([z.start for _, _, z in slices], np.int64),
        t_px=np.array([_pivot(p)[0] for p in tw.parts], float),
        t_py=np.array([_pivot(p)[1] for p in tw.parts], float),
        t_mass=np.array([p.sheave_mass if p.kind == "sprung" else p.total_mass for p in tw.parts], float),
        t_spring=np.array([p.spring_stiffness for p in tw.parts], float),
        t_axle=np.array([p.axle_height for p in tw.parts], float),
        t_inertia=np.array([p.inertia for p in tw.parts], float),
        t_pdamp=np.array([p.pivot_damping for p in tw.parts], float),
        **_trees(system),
        k_load=np.array([LOADS.get(c.load, 0) for c in cabs], np.int64),
        k_mass=np.array([c.mass for c in cabs], float),
        k_start=np.array([c.start for c in cabs], float),
        k_speed=np.array([c.speed for c in cabs], float),
        k_stiff=np.array([c.stiffness for c in cabs], float),
        k_weight=np.array([c.weight for c in cabs], float),
        k_dof=np.array([system.cabin_dof(i) if c.sprung else -1 for i, c in enumerate(cabs)], np.int64),
        **_stepped(system),
    )


# -- the compiled evaluation --------------------------------------------------------------------
@njit(cache=True)
def _rows(k, x, sines, cosines):
    """sin(k_n x_j), cos(k_n x_j) into (r, N) rows: rotation recurrence in n (k_n = n k_1)."""
    for j in range(x.shape[0]):
        step = k[0] * x[j]
        cs, sn = math.cos(step), math.sin(step)
        s, co = 0.0, 1.0
        for i in range(k.shape[0]):
            if i % ANCHOR == 0:
                arg = k[i] * x[j]
                s, co = math.sin(arg), math.cos(arg)
            else:
                s, co = s * cs + co * sn, co * cs - s * sn
            sines[j, i], cosines[j, i] = s, co


@njit(cache=True)
def _tree_points(p, i, theta, rate, x, y, xd, yd):
    """Battery ``i``: its rollers' (x, y absolute, dx/dt, dy/dt) into the contact arrays, m and m/s."""
    c0, nb = p.t_c0[i], p.b_count[i]
    for kk in range(p.t_c1[i] - c0):
        sx_sum = sy_sum = vx = vy = 0.0
        for b in range(nb):
            c, s = math.cos(theta[b]), math.sin(theta[b])
            sx = c * p.b_cpath[i, 0, kk, b] - s * p.b_cpath[i, 1, kk, b]
            sy = s * p.b_cpath[i, 0, kk, b] + c * p.b_cpath[i, 1, kk, b]
            sx_sum += sx
            sy_sum += sy
            vx -= sy * rate[b]
            vy += sx * rate[b]
        x[c0 + kk], y[c0 + kk] = p.t_px[i] + sx_sum, p.t_py[i] + sy_sum
        xd[c0 + kk], yd[c0 + kk] = vx, vy


@njit(cache=True)
def _contact_points(p, z, zd, x, y, xd, yd):
    """Every contact point and its velocity (x, y absolute, dx/dt, dy/dt), m and m/s (galerkin.supports)."""
    for i in range(p.t_kind.shape[0]):
        kind, c0, c1, z0 = p.t_kind[i], p.t_c0[i], p.t_c1[i], p.t_z0[i]
        if kind == 3:
            _tree_points(p, i, z[z0 : z0 + p.b_count[i]], zd[z0 : z0 + p.b_count[i]], x, y, xd, yd)
            continue
        for j in range(c0, c1):
            if kind == 2:
                c, s = math.cos(z[z0]), math.sin(z[z0])
                x[j] = p.t_px[i] + c * p.c_x[j] - s * p.c_y[j]
                y[j] = p.t_py[i] + s * p.c_x[j] + c * p.c_y[j]
                xd[j], yd[j] = -zd[z0] * (y[j] - p.t_py[i]), zd[z0] * (x[j] - p.t_px[i])
            else:
                x[j], y[j], xd[j], yd[j] = p.c_x[j], p.c_y[j], 0.0, 0.0
                if kind == 1:
                    y[j] += z[z0 + j - c0]
                    yd[j] = zd[z0 + j - c0]


@njit(cache=True)
def _green(p, a, b):
    """G(a, b) of the pinned string, m/N."""
    lo, hi = min(a, b), max(a, b)
    return lo * (p.gspan - hi) / (p.tension * p.gspan)


@njit(cache=True)
def _green_slope(p, x, q):
    """d/dx G(x, q), the mean of both sides at x = q, 0 for q on an anchor, 1/N (about xi: d/dxi)."""
    if not (0.0 < q < p.gspan):
        return 0.0
    kink = p.gspan - q if x < q else (-q if x > q else p.gspan / 2 - q)
    return kink / (p.tension * p.gspan)


@njit(cache=True)
def _piece(p, x):
    """The knot interval of x (clamped to the first and last), galerkin.modes.ModalBasis.xi_knots."""
    i = np.searchsorted(p.xi_x, x, side="right") - 1
    return min(max(i, 0), p.xi_x.shape[0] - 2)


@njit(cache=True)
def _xi(p, x):
    """xi(x), linear between the knots and beyond the anchors (galerkin.modes.ModalBasis.xi), m."""
    if not p.stepped or x <= 0.0:
        return x
    if x >= p.span:
        return p.gspan + (x - p.span)
    i = _piece(p, x)
    slope = (p.xi_v[i + 1] - p.xi_v[i]) / (p.xi_x[i + 1] - p.xi_x[i])
    return p.xi_v[i] + slope * (x - p.xi_x[i])


@njit(cache=True)
def _above_reference(p, x, y, xd, yd):
    """(height, its rate) of a point above the reference line (galerkin.supports.above_chord), m, m/s."""
    if not p.stepped:
        return y - p.chord * x, yd - p.chord * xd
    i = _piece(p, x)
    slope = (p.ref_y[i + 1] - p.ref_y[i]) / (p.xi_x[i + 1] - p.xi_x[i])
    return y - (p.ref_y[i] + slope * (x - p.xi_x[i])), yd - slope * xd


@njit(cache=True)
def _forces(R, gap, k, d, unilateral, given, force, own):
    """galerkin.points._solve_one: the forces and whether their active set settled (False: numpy path)."""
    r = gap.shape[0]
    F = np.zeros(r)
    if r == 0:
        return F, True
    active = np.empty(r, np.bool_)
    for j in range(r):
        active[j] = (unilateral[j] and gap[j] > 0) or not (unilateral[j] or given[j])
    A, b = np.empty((r, r)), np.empty(r)
    for _ in range(MAX_SWEEPS):
        for i in range(r):
            b[i] = (k[i] * gap[i] + d[i] if active[i] else 0.0) + (force[i] if given[i] else 0.0)
            for j in range(r):
                A[i, j] = k[i] * R[i, j] if active[i] else 0.0
            A[i, i] += own[i] if active[i] else 1.0
        F = np.linalg.solve(A, b)
        settled = True
        for i in range(r):
            pen = gap[i]
            for j in range(r):
                pen -= R[i, j] * F[j]
            new = (unilateral[i] and pen > 0 and k[i] * pen + d[i] > 0) or not (unilateral[i] or given[i])
            if new != active[i]:
                settled = False
            active[i] = new
        if settled:
            return F, True
    return F, False


@njit(cache=True)
def _tree_accelerations(p, i, theta, rate, F, slopes, acc):
    """Battery ``i``: theta'' (galerkin.battery.accelerations) into acc, rad/s^2."""
    nb, nbod, c0, g = p.b_count[i], p.b_bodies[i], p.t_c0[i], p.gravity
    M, Q = np.zeros((nb, nb)), np.zeros(nb)
    sx, sy = np.empty(nb), np.empty(nb)
    for q in range(nbod):
        cx = cy = 0.0
        for b in range(nb):
            c, s = math.cos(theta[b]), math.sin(theta[b])
            sx[b] = c * p.b_bpath[i, 0, q, b] - s * p.b_bpath[i, 1, q, b]
            sy[b] = s * p.b_bpath[i, 0, q, b] + c * p.b_bpath[i, 1, q, b]
            cx += sx[b] * rate[b] ** 2
            cy += sy[b] * rate[b] ** 2
        m = p.b_bmass[i, q]
        for a in range(nb):
            Q[a] += sx[a] * m * (cy - g) - sy[a] * m * cx
            for b in range(nb):
                M[a, b] += m * (sx[a] * sx[b] + sy[a] * sy[b])
    for b in range(nb):
        M[b, b] += p.b_inertia[i, b]
        parent = p.b_parent[i, b]
        moment = p.b_damp[i, b] * (rate[b] - (rate[parent] if parent >= 0 else 0.0))
        Q[b] -= moment
        if parent >= 0:
            Q[parent] += moment
    for kk in range(p.t_c1[i] - c0):  # the levers G = G_y (+ t G_x for the normal push)
        for b in range(nb):
            c, s = math.cos(theta[b]), math.sin(theta[b])
            lever = c * p.b_cpath[i, 0, kk, b] - s * p.b_cpath[i, 1, kk, b]
            if p.normal:
                lever += slopes[c0 + kk] * (s * p.b_cpath[i, 0, kk, b] + c * p.b_cpath[i, 1, kk, b])
            Q[b] -= lever * F[c0 + kk]
    acc[:] = np.linalg.solve(M, Q)


@njit(cache=True)
def _support_accelerations(p, z, zd, x, y, F, slopes, out):
    """Every tower's coordinate accelerations into out[:dofs] (galerkin.supports.support_accelerations)."""
    for i in range(p.t_kind.shape[0]):
        kind, c0, c1, z0 = p.t_kind[i], p.t_c0[i], p.t_c1[i], p.t_z0[i]
        if kind == 1:
            for j in range(c0, c1):
                out[z0 + j - c0] = (-p.t_spring[i] * z[z0 + j - c0] - F[j]) / p.t_mass[i]
        elif kind == 2:
            moment = p.t_mass[i] * p.gravity * p.t_axle[i] * math.sin(z[z0])
            for j in range(c0, c1):
                lever = -(x[j] - p.t_px[i])
                if p.normal:
                    lever -= (y[j] - p.t_py[i]) * slopes[j]
                moment += lever * F[j]
            out[z0] = (moment - p.t_pdamp[i] * zd[z0]) / p.t_inertia[i]
        elif kind == 3:
            nb = p.b_count[i]
            _tree_accelerations(p, i, z[z0 : z0 + nb], zd[z0 : z0 + nb], F, slopes, out[z0 : z0 + nb])


@njit(cache=True)
def _laws(p, t, z, on, x, y, k, force, own, sign, unilateral, given, row):
    """The contacts' and the cabins' law data (galerkin.points) and the cabins' points into the arrays;
    ``row``: each cabin's point-force row (-1 off the rope)."""
    for j in range(p.nc):
        k[j], sign[j], unilateral[j] = p.c_stiff[j], p.c_sign[j], True
    j = p.nc
    for i in range(on.shape[0]):
        if not on[i]:
            continue
        row[i] = j
        x[j] = min(p.k_start[i] + p.k_speed[i] * t, p.span)
        load = p.k_load[i]
        y[j] = z[p.k_dof[i]] if load > 0 else 0.0
        if load == 2 and (x[j] <= 0.0 or x[j] >= p.span):  # a tail mass on an anchor: no force
            given[j] = True
        elif load == 0:
            given[j], force[j] = True, -p.k_weight[i]
        elif load == 1:
            k[j] = p.k_stiff[i]
        else:
            k[j], own[j] = 1.0, 0.0
        j += 1


@njit(cache=True)
def _gaps(p, T, V, xs, y, xd, yd, sign, sines, cosines, gap, d, R):
    """The mirrored series gaps, contact damping forces and compliance R of galerkin.points.solve_sided
    (``xs``: the points' xi)."""
    r = xs.shape[0]
    for a in range(r):
        wa = 0.0
        for q in range(p.n):
            wa += sines[a, q] * T[q]
        gap[a] = sign[a] * (y[a] - wa)
        if p.damped and a < p.nc:  # the series part's penetration rate, with the contact's slide
            rate = slope = 0.0
            for q in range(p.n):
                rate += sines[a, q] * V[q]
                slope += p.k[q] * cosines[a, q] * T[q]
            if p.moving:
                rate += p.c_factor[a] * slope * xd[a] if p.stepped else slope * xd[a]
            d[a] = sign[a] * p.c_damp[a] * (yd[a] - rate)
        if p.residual:
            for b in range(a + 1):
                acc = _green(p, xs[a], xs[b])
                for q in range(p.n):
                    acc -= sines[a, q] * p.inv_k[q] * sines[b, q]
                R[a, b] = R[b, a] = sign[a] * sign[b] * acc


@njit(cache=True)
def _slopes(p, T, xs, F, load, cosines):
    """The rope's absolute mean slope at each contact, with the residual part (the normal push), 1 (``xs``:
    the points' xi; with a stepped tension the reference line's slope and dw/dxi times the step factor)."""
    slopes = np.zeros(p.nc)
    for a in range(p.nc):
        s = 0.0 if p.stepped else p.chord
        for q in range(p.n):
            folded = T[q] - (load[q] * p.inv_k[q] if p.residual else 0.0)
            s += p.k[q] * cosines[a, q] * folded
        if p.residual:
            for b in range(xs.shape[0]):
                s += F[b] * _green_slope(p, xs[a], xs[b])
        if p.stepped:
            s = p.c_factor[a] * (p.ref_y[-1] / p.gspan + s)
        slopes[a] = s
    return slopes


@njit(cache=True)
def evaluate(p, t, yv, on, parked, out):
    """f(t, y) of RopeSystem.rhs into ``out``; ``on``: per cabin, a point force on the rope now; ``parked``:
    per cabin, a sprung cabin that has left (its coordinate frozen). False: hand the state to numpy."""
    n, nz, nc = p.n, p.nz, p.nc
    m = n + nz
    T, z, V, zd = yv[:n], yv[n:m], yv[m : m + n], yv[m + n :]
    r = nc + int(on.sum())
    x, y, xd, yd = np.zeros(r), np.zeros(r), np.zeros(r), np.zeros(r)
    _contact_points(p, z, zd, x, y, xd, yd)
    k, d, force, own = np.zeros(r), np.zeros(r), np.zeros(r), np.ones(r)
    sign, unilateral, given = np.ones(r), np.zeros(r, np.bool_), np.zeros(r, np.bool_)
    row = np.full(on.shape[0], -1, np.int64)
    _laws(p, t, z, on, x, y, k, force, own, sign, unilateral, given, row)
    height = y[:nc].copy()  # absolute: the rocker's levers
    for j in range(nc):  # heights above the chord
        y[j], yd[j] = _above_reference(p, x[j], y[j], xd[j], yd[j])
    xs = x.copy()
    if p.stepped:  # the modes' coordinate
        for j in range(r):
            xs[j] = _xi(p, x[j])
    sines, cosines = np.empty((r, n)), np.empty((r, n))
    _rows(p.k, xs, sines, cosines)
    gap, R = np.empty(r), np.zeros((r, r))
    _gaps(p, T, V, xs, y, xd, yd, sign, sines, cosines, gap, d, R)
    F, settled = _forces(R, gap, k, d, unilateral, given, force, own)
    if not settled:
        return False
    F *= sign
    load = F @ sines  # sum_j F_j phi_j
    out[:n] = V
    if p.stepped:  # the full mass matrix: M^-1 (E_g - K T + load) - (c / mu) T'
        forces = np.empty(n)
        for q in range(n):
            forces[q] = p.gload[q] - p.stiff[q] * T[q] + load[q]
        acc = p.inv_mass @ forces
        for q in range(n):
            out[m + q] = acc[q] - p.damp_ratio * V[q]
    else:
        for q in range(n):
            out[m + q] = (p.gload[q] - p.stiff[q] * T[q] - p.damp[q] * V[q] + load[q]) / p.mass[q]
    out[n:m] = zd
    out[m + n :] = 0.0
    slopes = _slopes(p, T, xs, F, load, cosines) if p.normal else np.zeros(nc)
    _support_accelerations(p, z, zd, x, height, F, slopes, out[m + n :])
    for i in range(on.shape[0]):
        dof = p.k_dof[i]
        if row[i] >= 0 and dof >= 0:
            out[m + n + dof] = -F[row[i]] / p.k_mass[i] - p.gravity
        if parked[i]:
            out[n + dof] = out[m + n + dof] = 0.0
    return True


def compiled_rhs(system: RopeSystem, on_rope: bool | tuple[bool, ...]) -> Callable[[float, np.ndarray], np.ndarray]:
    """f(t, y) of ``system.rhs(on_rope)`` through :func:`evaluate` (the numpy one where it hands back)."""
    packed, reference = pack(system), system.rhs(on_rope)
    flags = system.on_flags(on_rope)
    on = np.array([o and c.point for c, o in zip(system.cabins, flags)], np.bool_)
    parked = np.array([c.sprung and not o for c, o in zip(system.cabins, flags)], np.bool_)
    size = 2 * (system.n + system.nz)

    def f(t: float, y: np.ndarray) -> np.ndarray:
        out = np.empty(size)
        try:
            if evaluate(packed, float(t), np.ascontiguousarray(y, dtype=float), on, parked, out):
                return out
        except np.linalg.LinAlgError:
            pass  # a singular law matrix: the numpy path says so in the model's terms
        return reference(t, y)

    return f
