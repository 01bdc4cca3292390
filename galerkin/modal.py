"""The "modal" integrator: exact oscillator propagation, Hermite hold on the point forces.

Every coordinate is a scalar oscillator m q'' + c q' + k q = u(t): each sine
mode (M_n, C_n, K_n), each sprung sheave (m_s, 0, k_s), the rocker (J, 0,
-m_tot g d cos phi_0, linearised weight moment at the static angle) and the
oscillator cabin (m, 0, 0). Only the point forces couple them. Over a fixed
step h each oscillator is propagated exactly (galerkin.holds) for an input
that is the Hermite interpolant of u and its first L - 1 time derivatives at
both step ends (L = ``LEVELS``; order 2L in h, A-stable like the Pade (L, L)
approximant it generalises). The forces and their first L - 1 derivatives at
the end of the step are the unknowns of one small linear system (L per force,
from the contact law, the cabin spring and their time derivatives; an active
set decides which contacts touch), so the stiff coupling is implicit and a
step costs O(N).

Approximations beyond the hold, of higher order in the prediction error: the
rocker's contact geometry (positions, levers, sliding terms) and the
nonlinear rest of its weight moment are taken at the end-of-step state
predicted from the derivatives at the step start, linearised in the angle;
a contact that closes or opens within a step is seen at the step end only,
and the cabin force stops at the first step end at or after it leaves.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from galerkin.holds import propagators
from galerkin.supports import rocker_points
from galerkin.system import RopeSystem
from validation.errors import SolverError
from validation.scenario import GalerkinSettings

#: Derivatives of each point force carried at the step ends (order 2 LEVELS).
LEVELS = 3


class Marcher:
    """Constants of one fixed-step run and the step itself."""

    def __init__(self, system: RopeSystem, h: float, levels: int, phi0: float):
        self.system, self.h, self.L = system, h, levels
        modes, tw, cab = system.modes, system.tower, system.cabin
        self.n, self.nz = system.n, system.nz
        self.no = self.n + self.nz
        self.nc, self.tdofs = tw.sheaves, tw.dofs
        self.osc = cab.load == "oscillator"
        self.r = self.nc + int(self.osc)
        self.yc = self.n + self.tdofs  # index of the cabin coordinate (oscillator)
        self.phi0 = phi0
        mass, damp, stiff = [modes.mass], [modes.damping], [modes.stiffness]
        self.weight_moment = tw.total_mass * system.gravity * tw.axle_height
        if tw.kind == "sprung":
            mass.append(np.full(tw.dofs, tw.sheave_mass))
            damp.append(np.zeros(tw.dofs))
            stiff.append(np.full(tw.dofs, tw.spring_stiffness))
        elif tw.kind == "rocker":
            mass.append([tw.inertia])
            damp.append([0.0])
            stiff.append([-self.weight_moment * math.cos(phi0)])
        if self.osc:
            mass.append([cab.mass])
            damp.append([0.0])
            stiff.append([0.0])
        self.mass, self.damp, self.stiff = (np.concatenate([np.asarray(a, float) for a in arr])
                                            for arr in (mass, damp, stiff))
        self.E, self.Cq, self.Cv = propagators(self.mass, self.damp, self.stiff, h, levels)
        self.binom = [[math.comb(l, i) for i in range(levels)] for l in range(levels)]

    # -- geometry -----------------------------------------------------------------
    def geometry(self, t: float, pred: np.ndarray) -> dict[str, Any]:
        """Point positions, mode-shape derivatives there and their motion at time t.

        ``pred``: predicted derivative levels Q*_k (rows), used for the rocker only.
        """
        sysm, tw, cab = self.system, self.system.tower, self.system.cabin
        k = sysm.modes.k
        geo: dict[str, Any] = {"on": cab.present and t < cab.exit_time}
        if tw.kind == "rocker":
            ph = pred[:, self.n]
            x, y = rocker_points(tw, ph[0])
            xi, eta = x - tw.pivot[0], y - tw.pivot[1]
            x1 = -eta * ph[1]
            x2 = -eta * ph[2] - xi * ph[1] ** 2
            x3 = -eta * ph[3] + 3 * (-xi) * ph[1] * ph[2] + eta * ph[1] ** 3
            geo.update(x=x, y=y, xi=xi, eta=eta, xd=[x1, x2, x3])
        else:
            geo.update(x=tw.sheave_x, y=tw.sheave_top, xd=[np.zeros(self.nc)] * 3)
        geo["shape"] = _shape_derivatives(k, geo["x"])  # (4, nc, N)
        if cab.present:
            xp = min(cab.start + cab.speed * t, cab.span)
            geo["xp"], geo["cabin_shape"] = xp, _shape_derivatives(k, np.array([xp]))[:, 0]  # (4, N)
        return geo

    def directions(self, geo) -> list[np.ndarray]:
        """d^i/dt^i of the input per unit force, i = 0..L-1, each (no, r)."""
        n, nc, tw, cab = self.n, self.nc, self.system.tower, self.system.cabin
        S, (x1, x2, _) = geo["shape"], geo["xd"]
        out = [np.zeros((self.no, self.r)) for _ in range(self.L)]
        rows = [S[0], S[1] * x1[:, None], S[2] * (x1**2)[:, None] + S[1] * x2[:, None]]
        for i in range(self.L):
            out[i][:n, :nc] = rows[i].T
        if tw.kind == "sprung":
            out[0][n:n + nc, :nc] = -np.eye(nc)
        elif tw.kind == "rocker":
            levers = [geo["xi"], x1, x2]
            for i in range(self.L):
                out[i][n, :nc] = -levers[i]
        if self.osc and geo["on"]:
            C, v = geo["cabin_shape"], cab.speed
            for i in range(self.L):
                out[i][:n, nc] = -C[i] * v**i
            out[0][self.yc, nc] = 1.0
        return out

    def known(self, geo, pred) -> np.ndarray:
        """Inputs that are no unknown force, and their derivatives, (L, no)."""
        sysm, cab, n = self.system, self.system.cabin, self.n
        K = np.zeros((self.L, self.no))
        K[0, :n] = sysm.modes.gravity_load
        if cab.load == "force" and geo["on"]:
            C = geo["cabin_shape"]
            for i in range(self.L):
                K[i, :n] -= cab.weight * cab.speed**i * C[i]
        if self.osc and geo["on"]:
            K[0, self.yc] = -cab.weight
        if sysm.tower.kind == "rocker":  # weight moment beyond its linearisation at phi0
            ph, c0, mgd = pred[:, n], math.cos(self.phi0), self.weight_moment
            rest = [mgd * (math.sin(ph[0]) - ph[0] * c0), mgd * (math.cos(ph[0]) - c0) * ph[1],
                    mgd * ((math.cos(ph[0]) - c0) * ph[2] - math.sin(ph[0]) * ph[1] ** 2)]
            K[:, n] += rest[: self.L]
        return K

    def laws(self, geo, pred) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Force laws at the step end: X = alpha + Lmat @ Q (Q = stacked levels).

        Also the level-0 penetration (alpha_p, row) for the active-set test.
        """
        n, no, L, r, nc = self.n, self.no, self.L, self.r, self.nc
        tw, cab = self.system.tower, self.system.cabin
        levels = L + 2
        Lmat, alpha = np.zeros((L * r, levels * no)), np.zeros(L * r)
        pen_rows, pen_alpha = np.zeros((levels, nc, levels * no)), np.zeros((levels, nc))
        R = geo["shape"][0]
        for j in range(nc):
            for l in range(levels):
                pen_rows[l, j, l * no:l * no + n] = -R[j]
            if tw.kind == "sprung":
                for l in range(levels):
                    pen_rows[l, j, l * no + n + j] = 1.0
            pen_alpha[0, j] = geo["y"][j] if tw.kind != "rocker" else 0.0
        if tw.kind == "rocker":
            self._rocker_penetration(geo, pred, pen_rows, pen_alpha)
        k, c = tw.contact_stiffness, tw.contact_damping
        for l in range(L):
            Lmat[l * r:l * r + nc] = k * pen_rows[l] + c * pen_rows[l + 1]
            alpha[l * r:l * r + nc] = k * pen_alpha[l] + c * pen_alpha[l + 1]
        if self.osc and geo["on"]:
            C, v, ks = geo["cabin_shape"], cab.speed, cab.stiffness
            for l in range(L):
                row = l * r + nc
                for i in range(l + 1):
                    Lmat[row, (l - i) * no:(l - i) * no + n] += ks * math.comb(l, i) * v**i * C[i]
                Lmat[row, l * no + self.yc] = -ks
        return alpha, Lmat, pen_alpha[0], pen_rows[0]

    def _rocker_penetration(self, geo, pred, rows, alpha) -> None:
        """p^(l) = p*^(l) + (-R) (T^(l) - T*^(l)) + beta (phi^(l) - phi*^(l)) on the rocker."""
        n, no = self.n, self.no
        S, xi, eta, y = geo["shape"], geo["xi"], geo["eta"], geo["y"]
        x1, x2, x3 = geo["xd"]
        ph = pred[:, n]
        W = np.einsum("ajn,bn->abj", S, pred[:4, :n])  # W[a, b, j] = d^a/dx^a d^b/dt^b w at x_j
        w = [W[0, 0], W[0, 1] + W[1, 0] * x1,
             W[0, 2] + 2 * W[1, 1] * x1 + W[2, 0] * x1**2 + W[1, 0] * x2,
             W[0, 3] + 3 * W[1, 2] * x1 + 3 * W[2, 1] * x1**2 + W[3, 0] * x1**3 + 3 * W[1, 1] * x2
             + 3 * W[2, 0] * x1 * x2 + W[1, 0] * x3]
        yd = [y, xi * ph[1], xi * ph[2] - eta * ph[1] ** 2, xi * ph[3] - 3 * eta * ph[1] * ph[2] - xi * ph[1] ** 3]
        beta = xi + eta * W[1, 0]
        for l in range(rows.shape[0]):
            p_star = yd[l] - w[l] if l < 4 else 0.0
            rows[l, :, l * no + n] = beta
            alpha[l] = p_star - (-W[0, l] + beta * ph[l]) if l < 4 else 0.0

    # -- the step -------------------------------------------------------------------
    def stack(self, q, v, U0, U1, D1=None):
        """Derivative levels Q_0..Q_{L+1} at the step end: (base, gain) if D1 given."""
        L, m, c, k = self.L, self.mass, self.damp, self.stiff
        E, Cq, Cv = self.E, self.Cq, self.Cv
        base = [E[0] * q + E[1] * v + np.einsum("dn,dn->n", Cq, np.vstack([U0, U1])),
                E[2] * q + E[3] * v + np.einsum("dn,dn->n", Cv, np.vstack([U0, U1]))]
        for lv in range(L):
            base.append((U1[lv] - c * base[-1] - k * base[-2]) / m)
        if D1 is None:
            return np.array(base), None
        gain = [np.einsum("ln,lnx->nx", Cq[L:], D1), np.einsum("ln,lnx->nx", Cv[L:], D1)]
        for lv in range(L):
            gain.append((D1[lv] - c[:, None] * gain[-1] - k[:, None] * gain[-2]) / m[:, None])
        return np.array(base), np.array(gain)

    def step(self, t1, q, v, U0, active):
        """Advance one step to t1; returns q1, v1, U1 (the end inputs) and the force data."""
        L, r, no, h = self.L, self.r, self.no, self.h
        U1_pred = np.array([sum(U0[l + i] * h**i / math.factorial(i) for i in range(L - l)) for l in range(L)])
        pred, _ = self.stack(q, v, U0, U1_pred)
        geo = self.geometry(t1, pred)
        D = self.directions(geo)
        K = self.known(geo, pred)
        D1 = np.zeros((L, no, L * r))  # U1_l = K_l + D1_l X
        for l in range(L):
            for m in range(l + 1):
                D1[l][:, m * r:(m + 1) * r] = self.binom[l][l - m] * D[l - m]
        base, gain = self.stack(q, v, U0, K, D1)
        alpha, Lmat, pen_alpha, pen_row = self.laws(geo, pred)
        flat_base, flat_gain = base.ravel(), gain.reshape(-1, L * r)
        law0 = alpha + Lmat @ flat_base
        Lam = Lmat @ flat_gain
        pen0, pen_gain = pen_alpha + pen_row @ flat_base, pen_row @ flat_gain
        if self.osc:
            active[self.nc] = geo["on"]
        X, count = _solve_active(law0, Lam, pen0, pen_gain, active, self.nc, r, L)
        q1 = base[0] + gain[0] @ X
        v1 = base[1] + gain[1] @ X
        U1 = K + np.einsum("lnx,x->ln", D1, X)
        return q1, v1, U1, X, count, geo["on"]


def _shape_derivatives(k: np.ndarray, x: np.ndarray) -> np.ndarray:
    """d^a/dx^a sin(k x), a = 0..3, shape (4, len(x), N)."""
    kx = np.multiply.outer(x, k)
    s, c = np.sin(kx), np.cos(kx)
    return np.array([s, k * c, -k**2 * s, -k**3 * c])


def _solve_active(law0, Lam, pen0, pen_gain, active, nc, r, L):
    """X = law0 + Lam X on the active forces (every level), X = 0 on the others."""
    size = L * r
    for count in range(1, 2 ** nc + 3):
        on = np.tile(active, L)
        A = np.eye(size) - Lam * on[:, None] * on[None, :]
        X = np.linalg.solve(A, np.where(on, law0, 0.0))
        pen = pen0 + pen_gain @ X
        value = law0[:nc] + Lam[:nc] @ X
        new = active.copy()
        new[:nc] = (pen > 0) & (value > 0)
        if np.array_equal(new, active):
            return X, count
        active[:] = new
    raise SolverError("modal integrator: the sheaves' contact set did not settle within one step")


def start_data(marcher: Marcher, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Input derivatives U0 (L, no) at t = 0 and the active set.

    Level l of the force laws needs the state derivatives up to l + 1, which need
    the input derivatives up to l - 1, so the levels follow one another. A second
    pass repeats it with the rocker geometry at the derivatives of the first.
    """
    L, r, no, nc = marcher.L, marcher.r, marcher.no, marcher.nc
    m, c, k = marcher.mass, marcher.damp, marcher.stiff
    Q = np.zeros((L + 2, no))
    Q[0], Q[1] = q, v
    active = np.ones(r, bool)
    for _ in range(2):
        geo = marcher.geometry(0.0, Q)
        D, K = marcher.directions(geo), marcher.known(geo, Q)
        alpha, Lmat, pen_alpha, pen_row = marcher.laws(geo, Q)
        active[:nc] = pen_alpha + pen_row @ Q.ravel() > 0
        if marcher.osc:
            active[nc] = geo["on"]
        X, U0 = np.zeros((L, r)), np.zeros((L, no))
        for lv in range(L):
            X[lv] = np.where(active, (alpha + Lmat @ Q.ravel())[lv * r:(lv + 1) * r], 0.0)
            U0[lv] = K[lv] + sum(math.comb(lv, i) * D[i] @ X[lv - i] for i in range(lv + 1))
            Q[lv + 2] = (U0[lv] - c * Q[lv + 1] - k * Q[lv]) / m
    return U0, active


def run_modal(system: RopeSystem, y0: np.ndarray, t_out: np.ndarray, settings: GalerkinSettings,
              progress: Callable[[float], None] | None, levels: int = LEVELS) -> tuple[np.ndarray, dict[str, Any]]:
    """March with the fixed step output_step / ceil(output_step / galerkin.step)."""
    dt_out = float(t_out[1] - t_out[0]) if len(t_out) > 1 else float(t_out[0])
    sub = max(1, math.ceil(dt_out / settings.step - 1e-9))
    h = dt_out / sub
    n, nz = system.n, system.nz
    phi0 = float(y0[n]) if system.tower.kind == "rocker" else 0.0
    mr = Marcher(system, h, levels, phi0)
    no = mr.no
    q, v = y0[:no].copy(), y0[no:].copy()
    U0, active = start_data(mr, q, v)
    states = np.empty((len(t_out), 2 * no))
    states[0] = y0
    steps, solves = (len(t_out) - 1) * sub, 0
    for i in range(steps):
        held = q[mr.yc] if mr.osc else 0.0
        q, v, U0, X, count, on = mr.step((i + 1) * h, q, v, U0, active)
        solves += count
        if mr.osc and not on:  # the cabin has left: its coordinate stays put
            q[mr.yc], v[mr.yc], U0[:, mr.yc] = held, 0.0, 0.0
        if (i + 1) % sub == 0:
            states[(i + 1) // sub] = np.concatenate([q, v])
            if progress is not None and ((i + 1) // sub) % 200 == 0:
                progress((i + 1) * h)
    return states, {"steps": steps, "step_s": h, "hold_levels": levels, "order": 2 * levels,
                    "active_set_solves": solves}
