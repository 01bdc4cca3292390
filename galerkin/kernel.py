"""The compiled march of the "modal" integrator: plain steps in one Numba loop.

The same discrete equations as galerkin.marcher.step (the reference, numpy),
written as loops over small arrays so that Numba compiles them; compiled
once per machine (``cache=True`` keeps the machine code on disk, so a later
process loads it). galerkin.modal hands this loop every run of plain steps
(length h, fixed contact set, no exit of the cabin and no pass of a contact
inside) and takes every other step itself (galerkin.modal.advance: where a
switch falls, the split): a step whose contact set changes is detected here,
not taken, and handed back. Those steps' pieces are compiled here too: a trial
step of any length (:func:`trial_step`), its propagators
(:func:`propagation_arrays`, galerkin.marcher.build_propagation) and the levels
at a known state after a switch or pass (:func:`levels_at`,
galerkin.marcher.levels_at). The plain-series "mass" cabin (its inertia) is not
here: that load takes the numpy steps throughout.

Differences from the reference are rounding only: the sums run in another
order, and the mode shapes sin(k_n x) come from a rotation recurrence
re-anchored every ANCHOR modes (1e-14 relative), so that a step costs O(N).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from galerkin.holds import hermite_map
from galerkin.marcher import Operators
from galerkin.supports import above_chord

#: Modes between exact sin/cos evaluations in the shape recurrence.
ANCHOR = 32
#: Floating-point freedoms of the reductions of the loop: reordered sums (so that they
#: vectorise) and fused multiply-adds; no assumption about NaN or infinity.
REDUCE = {"reassoc", "contract"}


class Constants(NamedTuple):
    """galerkin.marcher.Operators flattened into arrays and numbers for the compiled loop."""

    n: int
    no: int
    nc: int
    r: int
    L: int
    Lc: int
    nobs: int
    derivs: int
    yc: int
    rocker: bool
    spring: bool
    rigid: bool
    """The tail mass: its law holds no force of its own (R F = y_c - w_N) while it is on the rope."""
    inertial: bool
    coupled: bool
    present: bool
    force_load: bool
    body: np.ndarray
    mass: np.ndarray
    damp: np.ndarray
    stiff: np.ndarray
    k: np.ndarray
    scale: np.ndarray
    parity: np.ndarray
    gravity_input: np.ndarray
    """(L, no) oscillator-last (as every per-oscillator array of the loop)."""
    fixed_dir: np.ndarray
    """(L, r, no)."""
    fixed_obs: np.ndarray
    obs_modes: np.ndarray
    """(nobs,) whether an observation row may have mode entries (else only its fixed body entries)."""
    law_need: np.ndarray
    """(L r, P) the law matrix on the observed levels the step forms (:func:`observed_levels`)."""
    need_obs: np.ndarray
    """(P,) observation row of each observed level."""
    need_k: np.ndarray
    """(P,) its time-derivative level."""
    need_index: np.ndarray
    """(observations (L + 2),) position in the observed levels of observation o at level k (o (L + 2) + k), -1 if not formed."""
    kmax: int
    """Highest state level the laws and penetrations read (at least 1: q and v)."""
    law_const: np.ndarray
    frame: np.ndarray
    pivot_x: float
    pivot_y: float
    sheave_top: np.ndarray
    """Contact heights above the chord (fixed, sprung at rest), m."""
    chord: float
    """h / L of the chord, 1."""
    weight_moment: float
    rest_angle: float
    cab_start: float
    cab_speed: float
    cab_span: float
    cab_weight: float
    vpow: np.ndarray
    has_res: bool
    res_cabin: bool
    res_unknown: int
    force_sign: np.ndarray
    law_sign_rows: np.ndarray
    leibniz: np.ndarray
    inv_string: np.ndarray
    fixed_positions: np.ndarray
    tension: float
    span: float
    passes: np.ndarray
    """Times the cabin passes a contact at the static angle, s (galerkin.marcher.ResidualConstants)."""
    step_tol: float
    """1e-12 h, s: the margin of a pass inside a step."""


def observed_levels(ops: Operators) -> np.ndarray:
    """Sorted columns o (L + 2) + k of the law matrix's observations that a step forms.

    Those the laws read (nonzero columns) and the contacts' penetrations at the
    levels k < L that the switch test reads.
    """
    lay, width = ops.layout, ops.layout.levels + 2
    read = set(np.flatnonzero(np.any(ops.law_matrix != 0.0, axis=0)).tolist())
    read |= {j * width + lv for j in range(lay.contacts) for lv in range(lay.levels)}
    return np.array(sorted(read), dtype=np.int64)


def constants(ops: Operators) -> Constants:
    """The compiled loop's view of the operators of a run."""
    lay, sy, res = ops.layout, ops.system, ops.residual
    need, width = observed_levels(ops), lay.levels + 2
    index = np.full(lay.observations * width, -1)
    index[need] = np.arange(len(need))
    tw, cab = sy.tower, sy.cabin
    f64 = np.ascontiguousarray
    return Constants(
        n=lay.modes,
        no=lay.oscillators,
        nc=lay.contacts,
        r=lay.forces,
        L=lay.levels,
        Lc=lay.cabin_levels,
        nobs=lay.observations,
        derivs=lay.shape_derivatives,
        yc=lay.cabin_index,
        rocker=lay.rocker,
        spring=lay.spring_cabin,
        rigid=lay.rigid_cabin,
        inertial=lay.inertial_cabin,
        coupled=lay.coupled,
        present=lay.cabin_present,
        force_load=lay.load == "force",
        body=f64(lay.contact_body, dtype=np.int64),
        mass=f64(ops.mass),
        damp=f64(ops.damping),
        stiff=f64(ops.stiffness),
        k=f64(sy.modes.k),
        scale=f64(ops.shape_scale, dtype=float),
        parity=f64(ops.shape_parity, dtype=np.int64),
        gravity_input=f64(ops.gravity_input.T),
        fixed_dir=f64(ops.fixed_directions.transpose(1, 2, 0)),
        fixed_obs=f64(ops.fixed_observation),
        obs_modes=f64(
            [
                row < lay.contacts + lay.cabin_levels or np.any(ops.fixed_observation[row, : lay.modes] != 0.0)
                for row in range(lay.observations)
            ],
            dtype=np.bool_,
        ),
        law_need=f64(ops.law_matrix[:, need]),
        need_obs=f64(need // width, dtype=np.int64),
        need_k=f64(need % width, dtype=np.int64),
        need_index=f64(index, dtype=np.int64),
        kmax=int(max([1, *(need % width).tolist()])),
        law_const=f64(ops.law_constant),
        frame=f64(np.asarray(ops.frame, float).reshape(-1, 2)),
        pivot_x=float(tw.pivot[0]),
        pivot_y=float(tw.pivot[1]),
        sheave_top=f64(
            above_chord(tw, tw.sheave_x, tw.sheave_top) if not lay.rocker else np.zeros(lay.contacts), dtype=float
        ),
        chord=float(tw.chord_slope),
        weight_moment=float(ops.weight_moment),
        rest_angle=float(ops.rest_angle),
        cab_start=float(cab.start),
        cab_speed=float(cab.speed),
        cab_span=float(cab.span),
        cab_weight=float(cab.weight),
        vpow=f64(ops.speed_powers, dtype=float),
        has_res=res is not None,
        res_cabin=bool(res is not None and res.cabin_point),
        res_unknown=res.unknown_points if res else 0,
        force_sign=f64(res.force_sign if res else np.zeros(0)),
        law_sign_rows=f64(res.law_sign_rows if res else np.zeros(0)),
        leibniz=f64(res.leibniz if res else np.zeros((1, 1, 1))),
        inv_string=f64(res.inverse_string if res else np.zeros(0)),
        fixed_positions=f64(res.fixed_positions if res else np.zeros((lay.levels, lay.contacts))),
        tension=float(sy.modes.tension),
        span=float(sy.modes.span),
        passes=f64(res.passes if res else np.zeros(0), dtype=float),
        step_tol=1e-12 * ops.step,
    )


# -- pieces of a step ---------------------------------------------------------------------------
@njit(cache=True)
def _shape_rows(c, x):
    """d^a/dx^a sin(k x) at the points x (m), shape (count, len(x), N): rotation recurrence in n.

    The sines and cosines of a point first, then each derivative row from one of them.
    """
    N, derivs, k, scale, parity = c.k.shape[0], c.derivs, c.k, c.scale, c.parity
    out = np.empty((derivs, x.shape[0], N))
    sines, cosines = np.empty(N), np.empty(N)
    for p in range(x.shape[0]):
        step = k[0] * x[p]  # k_n = n k_1
        cs, sn = math.cos(step), math.sin(step)
        s, co = 0.0, 1.0
        for i in range(N):
            if i % ANCHOR == 0:
                arg = k[i] * x[p]
                s, co = math.sin(arg), math.cos(arg)
            else:
                s, co = s * cs + co * sn, co * cs - s * sn
            sines[i], cosines[i] = s, co
        for a in range(derivs):
            source = cosines if parity[a] else sines
            for i in range(N):
                out[a, p, i] = source[i] * scale[a, i]
    return out


@njit(cache=True, fastmath=REDUCE)
def _level_pairs(rows, scaled):
    """pairs[i, a, j, b] = sum_n scaled[i, a, n] rows[j, b, n] for i + j < L (symmetric: each pair once), m/N."""
    L, rr, N = rows.shape
    pairs = np.zeros((L, rr, L, rr))
    for i in range(L):
        for j in range(i, L - i):
            for a in range(rr):
                for b in range(a if i == j else 0, rr):
                    acc = 0.0
                    for n in range(N):
                        acc += scaled[i, a, n] * rows[j, b, n]
                    pairs[i, a, j, b] = acc
                    pairs[j, b, i, a] = acc
    return pairs


@njit(cache=True)
def _compliance_levels(c, positions, rows, scaled, side):
    """d^m/dt^m R(p_a(t), p_b(t)), (L, rr, rr), m/N (galerkin.residual.compliance_levels)."""
    L, rr, N = rows.shape
    key = np.empty(rr)
    for a in range(rr):
        rate = positions[1, a] if L > 1 else 0.0
        key[a] = positions[0, a] + side * 1e-9 * rate
    pairs = _level_pairs(rows, scaled)  # [i, a, j, b], i + j < L
    scale = 1.0 / (c.tension * c.span)
    out = np.zeros((L, rr, rr))
    for a in range(rr):
        for b in range(rr):
            first = key[a] <= key[b]
            for m in range(L):
                lo_m = positions[m, a] if first else positions[m, b]
                total = 0.0
                for i in range(m + 1):
                    j = m - i
                    lo_i = positions[i, a] if first else positions[i, b]
                    hi_j = positions[j, b] if first else positions[j, a]
                    total += c.leibniz[m, i, j] * (scale * lo_i * hi_j + pairs[i, a, j, b])
                out[m, a, b] = scale * c.span * lo_m - total
    return out


@njit(cache=True)
def _geometry(c, t, pred):
    """(O, contact_y, S, xi, eta, xd (3, nc), ph (4), cabin_rows (L, N)) at time t (galerkin.marcher.geometry).

    pred (L + 2, no): the predicted state levels (the rocker's angle and rates).
    """
    n, nc = c.n, c.nc
    O = c.fixed_obs.copy()
    ph = np.zeros(4)
    xi, eta, xd = np.zeros(nc), np.zeros(nc), np.zeros((3, nc))
    npts = nc if c.rocker else 0
    x = np.empty(npts + (1 if c.present else 0))
    contact_y = c.sheave_top.copy()
    if c.rocker:
        for a in range(min(4, pred.shape[0])):
            ph[a] = pred[a, n]
        co, s = math.cos(ph[0]), math.sin(ph[0])
        for j in range(nc):
            fx, fy = c.frame[j, 0], c.frame[j, 1]
            xi[j] = co * fx - s * fy
            eta[j] = s * fx + co * fy
            xd[0, j] = -eta[j] * ph[1]
            xd[1, j] = -eta[j] * ph[2] - xi[j] * ph[1] * ph[1]
            xd[2, j] = -eta[j] * ph[3] - 3 * xi[j] * ph[1] * ph[2] + eta[j] * ph[1] ** 3
            x[j] = c.pivot_x + xi[j]
            contact_y[j] = c.pivot_y + eta[j] - c.chord * x[j]
    if c.present:
        x[npts] = min(c.cab_start + c.cab_speed * t, c.cab_span)
    S = _shape_rows(c, x)
    if c.rocker:
        for j in range(nc):
            for i in range(n):
                O[j, i] = -S[0, j, i]
    if c.present:
        for a in range(c.Lc):
            for i in range(n):
                O[nc + a, i] = S[a, npts, i]
    cabin_rows = np.zeros((c.L, n))
    if c.present:
        for a in range(c.L):
            cabin_rows[a] = O[nc + a, :n]
    return O, contact_y, S, xi, eta, xd, ph, cabin_rows


@njit(cache=True)
def _directions(c, on, S, xi, xd, cabin_rows):
    """d^i/dt^i of the input per unit force, (L, r, no) (galerkin.marcher.directions)."""
    n, nc, L = c.n, c.nc, c.L
    D = c.fixed_dir.copy()
    if c.rocker:
        for j in range(nc):
            x1, x2, x3 = xd[0, j], xd[1, j], xd[2, j]
            for i in range(n):
                D[0, j, i] = S[0, j, i]
            if L > 1:
                for i in range(n):
                    D[1, j, i] = x1 * S[1, j, i]
            if L > 2:
                for i in range(n):
                    D[2, j, i] = x2 * S[1, j, i] + x1 * x1 * S[2, j, i]
            if L > 3:
                for i in range(n):
                    D[3, j, i] = x3 * S[1, j, i] + 3 * x1 * x2 * S[2, j, i] + x1**3 * S[3, j, i]
            D[0, j, n] = -xi[j]
            for lv in range(1, L):
                D[lv, j, n] = -xd[lv - 1, j]
    if c.coupled and on:
        for lv in range(L):
            for i in range(n):
                D[lv, nc, i] = -(cabin_rows[lv, i] * c.vpow[lv])
        if c.spring:
            D[0, nc, c.yc] = 1.0
    return D


@njit(cache=True)
def _known(c, on, ph, cabin_rows):
    """Inputs without an unknown force, (L, no), N/s^l (galerkin.marcher.known_inputs)."""
    n, L = c.n, c.L
    K = c.gravity_input.copy()
    if c.force_load and on:
        for lv in range(L):
            for i in range(n):
                K[lv, i] -= c.cab_weight * (cabin_rows[lv, i] * c.vpow[lv])
    if c.spring and on:
        K[0, c.yc] = -c.cab_weight
    if c.rocker:
        p0, p1, p2, p3 = ph[0], ph[1], ph[2], ph[3]
        s, co, c0, mgd = math.sin(p0), math.cos(p0), math.cos(c.rest_angle), c.weight_moment
        rest = (
            mgd * (s - p0 * c0),
            mgd * (co - c0) * p1,
            mgd * ((co - c0) * p2 - s * p1**2),
            mgd * ((co - c0) * p3 - 3 * s * p1 * p2 - co * p1**3),
        )
        for lv in range(L):
            K[lv, n] += rest[lv]
    return K


@njit(cache=True, fastmath=REDUCE)
def _shape_levels(S, pred, nc, n):
    """W[a, j, b] = sum_i S[a, j, i] pred[b, i] for a, b < 4 (zero beyond the predicted levels)."""
    W = np.zeros((4, nc, 4))
    for a in range(4):
        for j in range(nc):
            for b in range(min(4, pred.shape[0])):
                acc = 0.0
                for i in range(n):
                    acc += S[a, j, i] * pred[b, i]
                W[a, j, b] = acc
    return W


@njit(cache=True)
def _rocker_alpha(c, O, S, contact_y, xi, eta, xd, ph, pred, alpha):
    """The rocker's penetration constants into alpha, and beta into O (galerkin.marcher._rocker_penetration)."""
    n, nc, L = c.n, c.nc, c.L
    W = _shape_levels(S, pred, nc, n)  # [a, j, b] = d^a/dx^a d^b/dt^b w at contact j
    p0, p1, p2, p3 = ph[0], ph[1], ph[2], ph[3]
    for j in range(nc):
        W[1, j, 0] += c.chord  # the rope's slope at rest includes the chord's
        x1, x2, x3 = xd[0, j], xd[1, j], xd[2, j]
        b = xi[j] + eta[j] * W[1, j, 0]
        O[j, c.body[j]] = b
        rest = (
            contact_y[j] - b * p0,
            0.0,
            (xi[j] * p2 - eta[j] * p1 * p1) - (2 * W[1, j, 1] * x1 + W[2, j, 0] * x1 * x1 + W[1, j, 0] * x2) - b * p2,
            (
                (xi[j] * p3 - 3 * eta[j] * p1 * p2 - xi[j] * p1**3)
                - (
                    3 * W[1, j, 2] * x1
                    + 3 * W[2, j, 1] * x1 * x1
                    + W[3, j, 0] * x1**3
                    + 3 * W[1, j, 1] * x2
                    + 3 * W[2, j, 0] * x1 * x2
                    + W[1, j, 0] * x3
                )
                - b * p3
            ),
        )
        for lv in range(min(4, L + 2)):
            alpha[j, lv] = rest[lv]


@njit(cache=True)
def _residual_levels(c, t, on, D, cabin_rows, xi, xd, side):
    """(Rx (L, r, r), wk (L, r)): the residual compliance levels between the unknown forces and the
    known weight's part (galerkin.marcher.residual_terms); ``side`` -1 at a step end, +1 at a start."""
    n, nc, L, r = c.n, c.nc, c.L, c.r
    cabin = c.res_cabin and on  # off the rope the cabin's point carries no force
    rr = nc + (1 if cabin else 0)
    positions = np.zeros((L, rr))
    rows = np.empty((L, rr, n))
    for j in range(nc):
        for lv in range(L):
            if c.rocker:
                positions[lv, j] = c.pivot_x + xi[j] if lv == 0 else xd[lv - 1, j]
            else:
                positions[lv, j] = c.fixed_positions[lv, j]
            for i in range(n):
                rows[lv, j, i] = D[lv, j, i]
    if cabin:
        positions[0, nc] = min(c.cab_start + c.cab_speed * t, c.cab_span)
        if L > 1:
            positions[1, nc] = c.cab_speed
        for lv in range(L):
            for i in range(n):
                rows[lv, nc, i] = cabin_rows[lv, i] * c.vpow[lv]
    scaled = rows * c.inv_string
    Rm = _compliance_levels(c, positions, rows, scaled, side)
    ku = min(c.res_unknown, rr)
    Rx = np.zeros((L, r, r))
    for m in range(L):
        for a in range(ku):
            for b in range(ku):
                Rx[m, a, b] = Rm[m, a, b] * c.force_sign[b]
    wk = np.zeros((L, r))
    if cabin and not c.spring:
        for m in range(L):
            for j in range(nc):
                wk[m, j] = -c.cab_weight * Rm[m, j, nc]
    return Rx, wk


@njit(cache=True)
def _residual(c, t, on, D, cabin_rows, xi, xd):
    """(W (L r, L r), wk (L r)): the residual part of the point deflections' levels at a step end (galerkin.marcher)."""
    Rx, wk = _residual_levels(c, t, on, D, cabin_rows, xi, xd, -1.0)
    return _level_shift(Rx), wk.ravel()


@njit(cache=True)
def _level_shift(Rx):
    """W (L r, L r) with W[l r + a, l2 r + b] = binom(l, l - l2) Rx[l - l2, a, b]: the levels of R F (Leibniz)."""
    L, r = Rx.shape[0], Rx.shape[1]
    W = np.zeros((L * r, L * r))
    for lv in range(L):
        for l2 in range(lv + 1):
            mm = lv - l2
            coef = _binom(lv, mm)
            for a in range(r):
                for b in range(r):
                    W[lv * r + a, l2 * r + b] = coef * Rx[mm, a, b]
    return W


@njit(cache=True)
def _binom(a, b):
    out = 1.0
    for i in range(b):
        out = out * (a - i) / (i + 1)
    return out


# -- propagators of a step (galerkin.holds.propagators, galerkin.marcher.build_propagation) ----------
@njit(cache=True)
def _phi(z, count, inverse_factorials):
    """phi_0..phi_count of one complex z (galerkin.holds.phi_functions), (count + 1,)."""
    out = np.empty(count + 1, np.complex128)
    if abs(z) < 0.5:  # Taylor for the highest, then phi_j = z phi_(j+1) + 1/j! downward (stable)
        top = 0.0 + 0.0j
        for i in range(23, -1, -1):
            top = top * z + inverse_factorials[i + count]
        out[count] = top
        for j in range(count - 1, -1, -1):
            out[j] = z * out[j + 1] + inverse_factorials[j]
        return out
    out[0] = np.exp(z)
    for j in range(count):
        out[j + 1] = (out[j] - inverse_factorials[j]) / z
    return out


@njit(cache=True)
def _propagation(mass, damp, stiff, tau, L, hermite, inverse_factorials):
    """(full (L + 2, 2L + 2, no), predictor (L + 2, L + 2, no), gains ((L + 2) L, L, no)) of a step
    of length tau (s), oscillator-last; hermite = galerkin.holds.hermite_map(L, tau)."""
    no, count = mass.shape[0], 2 * L
    J = np.zeros((2, count, no))
    E = np.zeros((4, no))
    for o in range(no):
        m, c, k = mass[o], damp[o], stiff[o]
        if k == 0.0 and c == 0.0:  # double integrator
            E[0, o], E[1, o], E[2, o], E[3, o] = 1.0, tau, 0.0, 1.0
            for j in range(count):
                J[0, j, o] = tau ** (j + 2) * inverse_factorials[j + 2] / m
                J[1, j, o] = tau ** (j + 1) * inverse_factorials[j + 1] / m
            continue
        scale = c**2 + 4 * m * abs(k)
        disc = complex(c**2 - 4 * m * k, 0.0)
        if abs(disc) < 1e-12 * scale:  # critical damping: nudge
            disc = complex(1e-12 * scale, 0.0)
        root = np.sqrt(disc)
        l1, l2 = (-c + root) / (2 * m), (-c - root) / (2 * m)
        p1, p2 = _phi(l1 * tau, count, inverse_factorials), _phi(l2 * tau, count, inverse_factorials)
        d = l1 - l2
        e1, e2 = p1[0], p2[0]
        E[0, o] = ((l1 * e2 - l2 * e1) / d).real
        E[1, o] = ((e1 - e2) / d).real
        E[2, o] = (l1 * l2 * (e2 - e1) / d).real
        E[3, o] = ((l1 * e1 - l2 * e2) / d).real
        for j in range(count):
            sc = tau ** (j + 1) / m
            J[0, j, o] = (sc * (p1[j + 1] - p2[j + 1]) / d).real
            J[1, j, o] = (sc * (l1 * p1[j + 1] - l2 * p2[j + 1]) / d).real
    full = np.zeros((L + 2, 2 * L + 2, no))
    full[0, 0], full[0, 1], full[1, 0], full[1, 1] = E[0], E[1], E[2], E[3]
    for a in range(count):  # Cq, Cv = hermite^T J
        for b in range(count):
            hb = hermite[b, a]
            if hb != 0.0:
                for o in range(no):
                    full[0, 2 + a, o] += hb * J[0, b, o]
                    full[1, 2 + a, o] += hb * J[1, b, o]
    for kk in range(L):  # higher levels from the oscillator equation
        for i in range(2 * L + 2):
            for o in range(no):
                full[kk + 2, i, o] = (-damp[o] * full[kk + 1, i, o] - stiff[o] * full[kk, i, o]) / mass[o]
        for o in range(no):
            full[kk + 2, 2 + L + kk, o] += 1.0 / mass[o]
    predictor = full[:, : L + 2].copy()
    for kk in range(L + 2):
        for d in range(L):
            for lv in range(d + 1):
                coef = tau ** (d - lv) * inverse_factorials[d - lv]
                for o in range(no):
                    predictor[kk, 2 + d, o] += full[kk, 2 + L + lv, o] * coef
    gains = np.zeros(((L + 2) * L, L, no))
    for kk in range(L + 2):
        for m in range(L):
            for i in range(L - m):
                coef = _binom(m + i, i)
                for o in range(no):
                    gains[kk * L + m, i, o] = full[kk, 2 + L + m + i, o] * coef
    return full, predictor, gains


# -- the step ------------------------------------------------------------------------------------
@njit(cache=True)
def _solve(A, b):
    """x of A x = b for a small dense system (Gaussian elimination, partial pivoting; A, b overwritten).

    A zero pivot gives non-finite x, which the caller reports.
    """
    size = b.shape[0]
    for col in range(size):
        best, pivot = abs(A[col, col]), col
        for row in range(col + 1, size):
            if abs(A[row, col]) > best:
                best, pivot = abs(A[row, col]), row
        if pivot != col:
            for j in range(size):
                A[col, j], A[pivot, j] = A[pivot, j], A[col, j]
            b[col], b[pivot] = b[pivot], b[col]
        inverse = 1.0 / A[col, col]
        for row in range(col + 1, size):
            f = A[row, col] * inverse
            if f != 0.0:
                for j in range(col + 1, size):
                    A[row, j] -= f * A[col, j]
                b[row] -= f * b[col]
    x = np.empty(size)
    for row in range(size - 1, -1, -1):
        acc = b[row]
        for j in range(row + 1, size):
            acc -= A[row, j] * x[j]
        x[row] = acc / A[row, row]
    return x


@njit(cache=True)
def _predict(predictor, start, w, no):
    """Predicted end-of-step state levels (w, no) from the start data."""
    pred = np.zeros((w, no))
    for kk in range(w):
        row = pred[kk]
        for i in range(w):
            p, s = predictor[kk, i], start[i]
            for o in range(no):
                row[o] += p[o] * s[o]
    return pred


@njit(cache=True)
def _base(full, start, levels, no):
    """End state levels 0..levels-1 (levels, no) without the unknown forces."""
    base = np.zeros((levels, no))
    for kk in range(levels):
        row = base[kk]
        for i in range(full.shape[1]):
            p, s = full[kk, i], start[i]
            for o in range(no):
                row[o] += p[o] * s[o]
    return base


@njit(cache=True)
def _gain(gains, D, levels, L, r, no, rj):
    """gain[k, m r + j, o] = sum_i gains[k L + m, i, o] D[i, j, o]: the end levels per unit force level.

    Only the first rj force columns (the others, a cabin off the rope, have zero directions).
    """
    gain = np.zeros((levels, L * r, no))
    for kk in range(levels):
        for m in range(L):
            for i in range(L - m):
                g = gains[kk * L + m, i]
                for j in range(rj):
                    dj = D[i, j]
                    row = gain[kk, m * r + j]
                    for o in range(no):
                        row[o] += g[o] * dj[o]
    return gain


@njit(cache=True, fastmath=REDUCE)
def _observe(c, O, alpha, base, gain, rj):
    """(ob (P,), og (P, L r)): the observed levels the laws and penetrations need, ob + og X.

    Entry p is observation c.need_obs[p] at level c.need_k[p]; the contacts'
    penetration constants alpha (nc, L + 2) are added. With rj = nc (a cabin off
    the rope) the cabin's observations and force columns are left zero: its laws
    are out of force and its force levels zero.
    """
    count, Lr, no = c.need_obs.shape[0], gain.shape[1], O.shape[1]
    ob, og = np.zeros(count), np.zeros((count, Lr))
    n, r = c.n, c.r
    for p in range(count):
        obs, kk = c.need_obs[p], c.need_k[p]
        if rj < r and obs >= c.nc:
            continue
        modes = c.obs_modes[obs]  # a row without mode entries (y_c) has zeros there: only its body entries
        acc = alpha[obs, kk] if obs < c.nc else 0.0
        if modes:
            for o in range(n):
                acc += O[obs, o] * base[kk, o]
        for o in range(n, no):
            acc += O[obs, o] * base[kk, o]
        ob[p] = acc
        for b in range(Lr):
            if b % r >= rj:
                continue
            acc = 0.0
            if modes:
                for o in range(n):
                    acc += O[obs, o] * gain[kk, b, o]
            for o in range(n, no):
                acc += O[obs, o] * gain[kk, b, o]
            og[p, b] = acc
    return ob, og


@njit(cache=True)
def _force_system(c, ob, og, Wres, wk, active, on):
    """(A, rhs, law0, Lam) of X = law0 + Lam X on the active rows: A X = rhs."""
    Lr, count = og.shape[1], og.shape[0]
    law0, Lam = c.law_const.copy(), np.zeros((Lr, Lr))
    for a in range(Lr):
        for p in range(count):
            coef = c.law_need[a, p]
            if coef != 0.0:
                law0[a] += coef * ob[p]
                for b in range(Lr):
                    Lam[a, b] += coef * og[p, b]
    if c.has_res:
        for a in range(Lr):
            law0[a] += c.law_sign_rows[a] * wk[a]
            for b in range(Lr):
                Lam[a, b] += c.law_sign_rows[a] * Wres[a, b]
    rows_on = np.zeros(Lr)
    for lv in range(c.L):
        for j in range(c.r):
            rows_on[lv * c.r + j] = 1.0 if active[j] else 0.0
        if c.coupled:
            rows_on[lv * c.r + c.nc] = 1.0 if on else 0.0
    A, rhs = np.empty((Lr, Lr)), np.empty(Lr)
    for a in range(Lr):
        rhs[a] = law0[a] * rows_on[a]
        own = 0.0 if c.rigid and on and a % c.r == c.nc else 1.0  # galerkin.marcher.Operators.own_identity
        for b in range(Lr):
            A[a, b] = (own if a == b else 0.0) - Lam[a, b] * (rows_on[a] * rows_on[b])
    return A, rhs, law0, Lam


@njit(cache=True)
def _penetrations(c, X, ob, og, Wres, wk, law0, Lam, active):
    """(F (L, r), P (L, nc)) at the step end from the force levels X (an inactive contact's would-be force)."""
    L, r, nc, w = c.L, c.r, c.nc, c.L + 2
    Lr = L * r
    F = X.reshape(L, r).copy()
    P = np.zeros((L, nc))
    for j in range(nc):
        if not active[j]:
            F[0, j] = law0[j] + np.dot(Lam[j], X)
        for lv in range(L):
            p = c.need_index[j * w + lv]
            acc = ob[p]
            for b in range(Lr):
                acc += og[p, b] * X[b]
            if c.has_res:
                row = lv * r + j
                acc -= np.dot(Wres[row], X) + wk[row]
            P[lv, j] = acc
    return F, P


@njit(cache=True)
def _end_inputs(c, K, D, X):
    """U1 (L, no): the known inputs plus the force levels' part (Leibniz)."""
    L, r, no = c.L, c.r, c.no
    U1 = K.copy()
    for lv in range(L):
        for i in range(lv + 1):
            m = lv - i
            for j in range(r):
                f = _binom(lv, i) * X[m * r + j]
                if f != 0.0:
                    dj, row = D[i, j], U1[lv]
                    for o in range(no):
                        row[o] += f * dj[o]
    return U1


@njit(cache=True)
def step(c, full, predictor, gains, t0, tau, q, v, U0, active, on):
    """One step of length tau (s) with the contact set held: (q1, v1, U1 (L, no), F (L, r), P (L, nc), ok).

    galerkin.marcher.step with every per-oscillator array oscillator-last (the
    innermost loops run over the oscillators): full (L + 2, 2L + 2, no),
    predictor (L + 2, L + 2, no), gains ((L + 2) L, L, no), U0 (L, no). Only
    the state levels 0..c.kmax that the laws observe are formed, and only the
    observations they read. ok is False where the force system is singular or
    not finite.
    """
    no, nc, r, L = c.no, c.nc, c.r, c.L
    w, levels = L + 2, c.kmax + 1
    start = np.empty((2 * L + 2, no))
    start[0], start[1] = q, v
    start[2 : 2 + L] = U0
    pred = _predict(predictor, start, w, no) if c.rocker else np.zeros((w, no))
    t1 = t0 + tau
    O, contact_y, S, xi, eta, xd, ph, cabin_rows = _geometry(c, t1, pred)
    D = _directions(c, on, S, xi, xd, cabin_rows)
    K = _known(c, on, ph, cabin_rows)
    start[2 + L :] = K
    base = _base(full, start, levels, no)
    rj = nc if c.coupled and not on else r  # a cabin off the rope: no force, no law
    gain = _gain(gains, D, levels, L, r, no, rj)
    alpha = _penetration_constants(c, O, S, contact_y, xi, eta, xd, ph, pred)
    ob, og = _observe(c, O, alpha, base, gain, rj)
    Lr = L * r
    Wres, wk = np.zeros((Lr, Lr)), np.zeros(Lr)
    if c.has_res:
        Wres, wk = _residual(c, t1, on, D, cabin_rows, xi, xd)
    A, rhs, law0, Lam = _force_system(c, ob, og, Wres, wk, active, on)
    X = _solve(A, rhs)
    ok = np.isfinite(X.sum())
    F, P = _penetrations(c, X, ob, og, Wres, wk, law0, Lam, active)
    U1 = _end_inputs(c, K, D, X)
    q1, v1 = base[0].copy(), base[1].copy()
    for b in range(Lr):
        xb = X[b]
        g0, g1 = gain[0, b], gain[1, b]
        for o in range(no):
            q1[o] += g0[o] * xb
            v1[o] += g1[o] * xb
    return q1, v1, U1, F, P, ok


# -- levels at a known state ----------------------------------------------------------------------
@njit(cache=True)
def _penetration_constants(c, O, S, contact_y, xi, eta, xd, ph, Q):
    """alpha (nc, L + 2) at the state levels Q (L + 2, no), and a rocker's beta column into O."""
    alpha = np.zeros((c.nc, c.L + 2))
    if c.rocker:
        _rocker_alpha(c, O, S, contact_y, xi, eta, xd, ph, Q, alpha)
    else:
        for j in range(c.nc):
            alpha[j, 0] = contact_y[j]
    return alpha


@njit(cache=True)
def _observed(c, O, alpha, Q, obs, kk):
    """Observation obs at level kk of the state levels Q (L + 2, no), a contact's with its constant."""
    acc = alpha[obs, kk] if obs < c.nc else 0.0
    for o in range(c.no):
        acc += O[obs, o] * Q[kk, o]
    return acc


@njit(cache=True)
def _law_level(c, O, alpha, Q, lv):
    """(r,) the force laws of level lv without the unknown forces' residual part (galerkin.marcher.laws)."""
    r = c.r
    out = np.empty(r)
    for j in range(r):
        a = lv * r + j
        acc = c.law_const[a]
        for p in range(c.need_obs.shape[0]):
            coef = c.law_need[a, p]
            if coef != 0.0:
                acc += coef * _observed(c, O, alpha, Q, c.need_obs[p], c.need_k[p])
        out[j] = acc
    return out


@njit(cache=True)
def _accelerate(c, U, Q, lv):
    """Q[lv + 2] from the oscillator equations at input level lv."""
    for o in range(c.no):
        Q[lv + 2, o] = (U[lv, o] - c.damp[o] * Q[lv + 1, o] - c.stiff[o] * Q[lv, o]) / c.mass[o]


@njit(cache=True)
def _residual_solve(c, F, Rx, wk, active, lv):
    """F[lv] with the residual flexibility: (I - s Rx_0) F_lv = F_lv + s (wk_lv + sum binom Rx_m F_(lv-m))."""
    r = c.r
    A, rhs = np.empty((r, r)), np.empty(r)
    for a in range(r):
        lower = wk[lv, a]
        for m in range(1, lv + 1):
            coef = _binom(lv, m)
            for b in range(r):
                lower += coef * Rx[m, a, b] * F[lv - m, b]
        sign = c.law_sign_rows[a] if active[a] else 0.0
        own = 0.0 if c.rigid and a == c.nc and active[a] else 1.0  # galerkin.marcher._own
        for b in range(r):
            A[a, b] = (own if a == b else 0.0) - sign * Rx[0, a, b]
        rhs[a] = F[lv, a] + sign * lower
    F[lv] = _solve(A, rhs)


@njit(cache=True)
def levels_at(c, t, exit_time, q, v, active_in, given):
    """(U (L, no), active (r,), F (L, r), P (L, nc)) at a known state (galerkin.marcher.levels_at).

    Level l of the laws needs the state derivatives up to l + 1, which need the
    inputs up to l - 1: the levels follow one another, in two passes (the rocker's
    geometry at the derivatives of the first). Without ``given`` the touching
    contacts are active. Not for the plain-series "mass" cabin (its inertia).
    """
    no, nc, r, L = c.no, c.nc, c.r, c.L
    Q = np.zeros((L + 2, no))
    Q[0], Q[1] = q, v
    active = active_in.copy() if given else np.ones(r, np.bool_)
    on = c.present and t < exit_time
    F, U = np.zeros((L, r)), np.zeros((L, no))
    Rx, wk = np.zeros((L, r, r)), np.zeros((L, r))
    for _ in range(2):
        O, contact_y, S, xi, eta, xd, ph, cabin_rows = _geometry(c, t, Q)
        D = _directions(c, on, S, xi, xd, cabin_rows)
        K = _known(c, on, ph, cabin_rows)
        if c.has_res:
            Rx, wk = _residual_levels(c, t, on, D, cabin_rows, xi, xd, 1.0)
        alpha = _penetration_constants(c, O, S, contact_y, xi, eta, xd, ph, Q)
        if not given:
            for j in range(nc):
                active[j] = _observed(c, O, alpha, Q, j, 0) > 0
        if c.coupled:  # a tail mass on an anchor loads the anchor, not the rope (R = 0 there)
            x = min(c.cab_start + c.cab_speed * t, c.cab_span)
            active[nc] = on and not (c.rigid and (x <= 0.0 or x >= c.cab_span))
        F[:, :], U[:, :] = 0.0, 0.0
        for lv in range(L):
            U[lv] = K[lv]
            for i in range(1, lv + 1):
                coef = _binom(lv, i)
                for j in range(r):
                    U[lv] += (coef * F[lv - i, j]) * D[i, j]
            _accelerate(c, U, Q, lv)
            alpha = _penetration_constants(c, O, S, contact_y, xi, eta, xd, ph, Q)
            law = _law_level(c, O, alpha, Q, lv)
            for j in range(r):
                F[lv, j] = law[j] if active[j] else 0.0
            if c.has_res:
                _residual_solve(c, F, Rx, wk, active, lv)
            for j in range(r):
                U[lv] += F[lv, j] * D[0, j]
            _accelerate(c, U, Q, lv)
    alpha = _penetration_constants(c, O, S, contact_y, xi, eta, xd, ph, Q)
    W, X = _level_shift(Rx), F.ravel()
    P = np.zeros((L, nc))
    for lv in range(L):
        for j in range(nc):
            acc = _observed(c, O, alpha, Q, j, lv)
            if c.has_res:
                acc -= np.dot(W[lv * r + j], X) + wk[lv, j]
            P[lv, j] = acc
    return U, active, F, P


@njit(cache=True)
def switches(c, active, F0, P0, F1, P1, samples, reach):
    """Whether a contact opens or closes in or at the end of a step (galerkin.modal._switches)."""
    L = c.L
    for j in range(c.nc):
        on = active[j]
        if on and F1[0, j] < 0:
            return True
        if not on and P1[0, j] > 0 and F1[0, j] > 0:
            return True
        g = np.empty(2 * L)
        for lv in range(L):
            g[lv] = F0[lv, j] if on else -P0[lv, j]
            g[L + lv] = F1[lv, j] if on else -P1[lv, j]
        bound = 0.0
        for lv in range(1, L):
            bound += reach[lv - 1] * max(abs(g[lv]), abs(g[L + lv]))
        if min(g[0], g[L]) <= 4.0 * bound:
            values = np.dot(samples, g)
            for s in range(values.shape[0]):
                if values[s] <= 0:
                    return True
    return False


@njit(cache=True)
def rocker_pass(c, t0, t1, q, v, h):
    """Whether the cabin passes a moving rocker contact inside (t0, t1) (galerkin.marcher.pass_time)."""
    near = False
    for p in c.passes:
        near = near or (t0 - 10 * h < p < t1 + 10 * h)
    if not near:
        return False
    for j in range(c.nc):
        fx, fy = c.frame[j, 0], c.frame[j, 1]
        t = t0
        for _ in range(4):
            phi = q[c.n] + v[c.n] * (t - t0)
            t = (c.pivot_x + math.cos(phi) * fx - math.sin(phi) * fy - c.cab_start) / c.cab_speed
        if t0 + c.step_tol < t < t1 - c.step_tol:
            return True
    return False


@njit(cache=True)
def march(
    c,
    full,
    predictor,
    gains,
    dense,
    h,
    exit_time,
    first,
    last,
    q,
    v,
    U,
    F,
    P,
    active,
    held,
    out_step,
    out_dense,
    k,
    states,
    samples,
    reach,
):
    """Plain steps first..last-1 of length h (s), in place on q, v, U, F, P; outputs into states.

    Stops before a step whose contact set changes or in which the cabin passes a
    rocker contact. out_step[k] / out_dense[k]: the step after which output k is
    due and its dense-output table (-1: the step end). Returns (the next step,
    the next output, held y_c, status: 0 done, 1 switch or pass ahead, 2 failure).
    """
    no = c.no
    s = first
    while s < last:
        t0 = s * h
        on = c.present and t0 < exit_time
        if c.rocker and c.passes.shape[0] and rocker_pass(c, t0, (s + 1) * h, q, v, h):
            return s, k, held, 1
        q1, v1, U1, F1, P1, ok = step(c, full, predictor, gains, t0, h, q, v, U, active, on)
        if not ok:
            return s, k, held, 2
        if c.nc and switches(c, active, F, P, F1, P1, samples, reach):
            return s, k, held, 1
        t1 = (s + 1) * h
        if c.spring:
            if not (t1 < exit_time):  # the cabin has left: its coordinate stays put
                q1[c.yc], v1[c.yc] = held, 0.0
                U1[:, c.yc] = 0.0
            else:
                held = q1[c.yc]
        while k < out_step.shape[0] and out_step[k] == s:
            d = out_dense[k]
            if d < 0:
                for o in range(no):
                    states[k, o], states[k, no + o] = q1[o], v1[o]
            else:
                C = dense[d]
                L = U.shape[0]
                for o in range(no):
                    a0, a1 = C[o, 0, 0] * q[o] + C[o, 0, 1] * v[o], C[o, 1, 0] * q[o] + C[o, 1, 1] * v[o]
                    for i in range(L):
                        a0 += C[o, 0, 2 + i] * U[i, o] + C[o, 0, 2 + L + i] * U1[i, o]
                        a1 += C[o, 1, 2 + i] * U[i, o] + C[o, 1, 2 + L + i] * U1[i, o]
                    states[k, o], states[k, no + o] = a0, a1
            k += 1
        q[:], v[:], U[:, :], F[:, :], P[:, :] = q1, v1, U1, F1, P1
        s += 1
    return s, k, held, 0


# -- the plan of a run ------------------------------------------------------------------------------
class Plan(NamedTuple):
    """What the compiled loop needs beyond the operators: tables of h, outputs, the steps it must leave."""

    constants: Constants
    full: np.ndarray
    predictor: np.ndarray
    gains: np.ndarray
    dense: np.ndarray
    """(tables, no, 2, 2L + 2) dense output of the distinct output offsets in a plain step."""
    out_step: np.ndarray
    """(outputs,) the step after which each output is due."""
    out_dense: np.ndarray
    """(outputs,) its dense table, -1 at the step end."""
    special: np.ndarray
    """Sorted steps the numpy march takes (the cabin's exit or a pass of a contact inside, a short step)."""
    samples: np.ndarray
    """(15, 2L) Hermite sample weights of h (galerkin.modal.Tables.sample_weights)."""
    reach: np.ndarray
    """(L - 1,) (h / 2)^l / l!."""
    steps: int
    """Steps of the whole run."""


def plan(
    ops: Operators, arrays: tuple, dense_output, sample_weights: np.ndarray, t_out: np.ndarray, special: np.ndarray
) -> Plan:
    """The plan of a run: arrays = :func:`propagation_arrays` of h; dense_output(sigma, h) the dense tables (s)."""
    h, L = ops.step, ops.layout.levels
    out_step, out_dense, keys, steps = _outputs(t_out, h)
    no = ops.layout.oscillators
    dense = np.zeros((max(len(keys), 1), no, 2, 2 * L + 2))
    for sigma, index in keys.items():
        dense[index] = dense_output(sigma, h)
    reach = np.array([(h / 2) ** lv / math.factorial(lv) for lv in range(1, L)] or [0.0])

    full, predictor, gains = arrays
    return Plan(
        constants=constants(ops),
        full=full,
        predictor=predictor,
        gains=gains,
        dense=dense,
        out_step=out_step,
        out_dense=out_dense,
        special=np.asarray(special, np.int64),
        samples=np.ascontiguousarray(sample_weights),
        reach=reach,
        steps=steps,
    )


#: 1 / n! for the phi-functions' Taylor series (n up to 23 + 2 L).
INVERSE_FACTORIALS = np.array([1.0 / math.factorial(i) for i in range(48)])


def propagation_arrays(ops: Operators, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(full, predictor, gains) of galerkin.marcher.build_propagation(ops, tau), compiled and oscillator-last
    (the same numbers to rounding)."""
    L = ops.layout.levels
    return _propagation(ops.mass, ops.damping, ops.stiffness, tau, L, hermite_map(L, tau), INVERSE_FACTORIALS)


def known_levels(c: Constants, t: float, exit_time: float, q, v, active=None) -> tuple:
    """galerkin.marcher.levels_at compiled: (inputs (no, L), active (r,), forces (L, r), penetrations (L, nc))."""
    given = active is not None
    start = np.array(active, np.bool_) if given else np.ones(c.r, np.bool_)
    U, act, F, P = levels_at(c, t, exit_time, np.ascontiguousarray(q), np.ascontiguousarray(v), start, given)
    return np.ascontiguousarray(U.T), act, F, P


def trial_step(c: Constants, arrays: tuple, t0: float, tau: float, q, v, inputs, active, on: bool) -> tuple:
    """One compiled step of length tau (s) from t0 with arrays = :func:`propagation_arrays` of tau:
    (q1, v1, inputs (no, L), forces (L, r), penetrations (L, nc), ok)."""
    full, predictor, gains = arrays
    q1, v1, U1, F, P, ok = step(c, full, predictor, gains, t0, tau, q, v, np.ascontiguousarray(inputs.T), active, on)
    return q1, v1, np.ascontiguousarray(U1.T), F, P, ok


def _outputs(t_out: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, dict[float, int], int]:
    """(out_step, out_dense, the dense offsets sigma (s) by table, steps) of plain steps of h, s.

    The output bookkeeping of galerkin.modal.run_modal: output k is due after the
    first step whose end (the run's end for the last) reaches t_out[k] within
    1e-9 h; inside that step it is dense output at sigma = t_out[k] - s h.
    """
    t_end, t = float(t_out[-1]), np.asarray(t_out[1:], float)
    s = np.maximum(np.floor(t / h).astype(np.int64) - 2, 0)
    while True:  # from below to the first step that reaches each output (one or two rounds)
        late = t > np.minimum((s + 1) * h, t_end) + 1e-9 * h
        if not late.any():
            break
        s = s + late
    s = np.maximum.accumulate(s)
    sigma = t - s * h
    inside = sigma < h * (1 - 1e-9)
    keys: dict[float, int] = {}
    out_dense = np.full(len(t_out), -1, np.int64)
    out_dense[1:][inside] = [keys.setdefault(x, len(keys)) for x in np.round(sigma[inside], 12).tolist()]
    return np.concatenate([[0], s]).astype(np.int64), out_dense, keys, int(s[-1]) + 1 if len(t) else 0


def run_plain(
    pl: Plan,
    h: float,
    exit_time: float,
    first: int,
    last: int,
    q,
    v,
    U,
    F,
    P,
    active,
    held: float,
    k: int,
    states: np.ndarray,
) -> tuple[int, int, float, int]:
    """Plain steps first..last-1 on copies of the march state; returns (step, output, held, status)
    and leaves the state in q, v, U (L, no), F, P (status: 0 reached last, 1 a contact switch ahead, 2 failure)."""
    return march(
        pl.constants,
        pl.full,
        pl.predictor,
        pl.gains,
        pl.dense,
        h,
        exit_time,
        first,
        last,
        q,
        v,
        U,
        F,
        P,
        active,
        held,
        pl.out_step,
        pl.out_dense,
        k,
        states,
        pl.samples,
        pl.reach,
    )
