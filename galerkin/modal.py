"""The "modal" integrator: exact oscillator propagation, Hermite hold on the point forces.

Every coordinate is a scalar oscillator m q'' + c q' + k q = u(t): each sine
mode (M_n, C_n, K_n), each sprung sheave (m_s, 0, k_s), the rocker (J, 0,
-m_tot g d cos phi_0: its weight moment linearised at the static angle) and
the oscillator cabin (m, 0, 0). Only the point forces couple them. Over a
fixed step h each oscillator is propagated exactly (galerkin.holds) for an
input equal to the Hermite interpolant of u and its first L - 1 time
derivatives at both step ends (L = ``LEVELS``: order 2L in h). The point
forces and their first L - 1 derivatives at the step end are the unknowns of
one small linear system (the contact law, the cabin spring and their time
derivatives, which follow from the oscillator equations), so the stiff
coupling is implicit and a step costs O(N L^2 r) with r point forces.
A contact that opens or closes inside a step is located on the Hermite
polynomial of its force or penetration and the step is split there.

Approximations beyond the hold, of higher order in the prediction error: the
rocker's contact geometry (positions, levers, sliding terms) and the
nonlinear rest of its weight moment are taken at the end-of-step state
predicted from the derivatives at the step start, the contact heights
linearised in the angle (with contact damping on a rocker and L = 4, the
fourth derivative of the penetration keeps its linear part only); the cabin
force stops at the first step end at or after it leaves (its modal load
vanishes at x = L anyway).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from galerkin.holds import hermite_map, propagators
from galerkin.supports import rocker_points
from galerkin.system import RopeSystem
from validation.errors import SolverError
from validation.scenario import GalerkinSettings

#: Derivatives of each point force carried at the step ends (order 2 LEVELS).
LEVELS = 4


def shape_rows(k: np.ndarray, x: np.ndarray, count: int) -> np.ndarray:
    """d^a/dx^a sin(k x) for a < count, shape (count, len(x), N)."""
    kx = np.multiply.outer(x, k)
    s, c = np.sin(kx), np.cos(kx)
    pattern = [s, c, -s, -c]
    return np.array([k**a * pattern[a % 4] for a in range(count)])


class Marcher:
    """Constants of one fixed-step run and the step itself."""

    def __init__(self, system: RopeSystem, h: float, levels: int, phi0: float):
        if not 1 <= levels <= 4:
            raise ValueError("levels must be 1..4")
        self.system, self.h, self.L, self.phi0 = system, h, levels, phi0
        modes, tw, cab = system.modes, system.tower, system.cabin
        self.n, self.nz = system.n, system.nz
        self.no = self.n + self.nz
        self.nc, self.tdofs = tw.sheaves, tw.dofs
        self.osc = cab.load == "oscillator"
        self.r = self.nc + int(self.osc)
        self.yc = self.n + self.tdofs
        self.rocker = tw.kind == "rocker"
        self.weight_moment = tw.total_mass * system.gravity * tw.axle_height
        self.mass, self.damp, self.stiff = self._oscillators()
        L, n, nc = levels, self.n, self.nc
        self.gravity = np.zeros((L, self.no))
        self.gravity[0, :n] = modes.gravity_load
        self.extra = {"sprung": n + np.arange(nc), "rocker": np.full(nc, n)}.get(tw.kind, np.zeros(nc, int))
        self.beta = np.ones(nc) if tw.kind == "sprung" else np.zeros(nc)
        self.count = max(L, 4) if self.rocker else L
        if not self.rocker and nc:
            self.contact_rows = shape_rows(modes.k, tw.sheave_x, self.count)
        # U1_l = sum_i binom(l, i) D_i X_{l-i}: selection tensor B[l, i, m]
        self.B = np.zeros((L, L, L))
        for lv in range(L):
            for i in range(lv + 1):
                self.B[lv, i, lv - i] = math.comb(lv, i)
        v = cab.speed
        self.cabin_weights = np.zeros((L, L, L + 2))  # [l, i, level]: binom(l, i) v^i at level l - i
        for lv in range(L):
            for i in range(lv + 1):
                self.cabin_weights[lv, i, lv - i] = math.comb(lv, i) * v**i
        self._cache: dict[float, tuple[np.ndarray, ...]] = {}
        self._buf = np.zeros((2 * L + 2, self.no))

    def _oscillators(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        modes, tw, cab = self.system.modes, self.system.tower, self.system.cabin
        mass, damp, stiff = [modes.mass], [modes.damping], [modes.stiffness]
        if tw.kind == "sprung":
            mass.append(np.full(tw.dofs, tw.sheave_mass))
            damp.append(np.zeros(tw.dofs))
            stiff.append(np.full(tw.dofs, tw.spring_stiffness))
        elif tw.kind == "rocker":
            mass.append([tw.inertia])
            damp.append([0.0])
            stiff.append([-self.weight_moment * math.cos(self.phi0)])
        if self.osc:
            mass.append([cab.mass])
            damp.append([0.0])
            stiff.append([0.0])
        return tuple(np.concatenate([np.asarray(a, float) for a in arr]) for arr in (mass, damp, stiff))

    def tensors(self, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Pi, Pi_pred, H) for a step of length tau (cached; events need other lengths).

        Q_k(end) = sum_i Pi[k, i] * [q, v, U0_0.., U1_0..]_i for the derivative
        levels k = 0..L+1; Pi_pred does the same with U1 extrapolated from U0;
        H[k, m, i] weighs direction D_i in the gain of force level m.
        """
        if tau in self._cache:
            return self._cache[tau]
        if len(self._cache) > 64:
            self._cache = {key: val for key, val in self._cache.items() if key == self.h}
        L, no = self.L, self.no
        E, Cq, Cv = propagators(self.mass, self.damp, self.stiff, tau, L)
        Pi = np.zeros((L + 2, 2 * L + 2, no))
        Pi[0, 0], Pi[0, 1], Pi[0, 2:] = E[0], E[1], Cq
        Pi[1, 0], Pi[1, 1], Pi[1, 2:] = E[2], E[3], Cv
        for k in range(L):
            Pi[k + 2] = (-self.damp * Pi[k + 1] - self.stiff * Pi[k]) / self.mass
            Pi[k + 2, 2 + L + k] += 1.0 / self.mass
        taylor = np.array([[tau ** (d - lv) / math.factorial(d - lv) if d >= lv else 0.0 for d in range(L)]
                           for lv in range(L)])
        Pi_pred = Pi[:, : L + 2].copy()
        Pi_pred[:, 2:] += np.einsum("kln,ld->kdn", Pi[:, 2 + L:], taylor)
        H = np.zeros((L + 2, L, L, no))
        for m in range(L):
            for i in range(L - m):
                H[:, m, i] = Pi[:, 2 + L + m + i] * math.comb(m + i, i)
        self._cache[tau] = (Pi, Pi_pred, H)
        return self._cache[tau]

    # -- geometry, directions, known inputs ----------------------------------------------
    def geometry(self, t: float, pred: np.ndarray | None, on: bool) -> dict[str, Any]:
        """Contact points, their motion and the mode-shape rows there; the cabin's at time t.

        ``on``: whether the cabin loads the rope at t (a step ending at the exit
        time sees it on, its left limit; the next step starts without it).
        """
        sysm, tw, cab, nc = self.system, self.system.tower, self.system.cabin, self.nc
        geo: dict[str, Any] = {"on": on}
        if self.rocker:
            ph = pred[:, self.n]
            x, y = rocker_points(tw, ph[0])
            xi, eta = x - tw.pivot[0], y - tw.pivot[1]
            x1 = -eta * ph[1]
            x2 = -eta * ph[2] - xi * ph[1] ** 2
            x3 = -eta * ph[3] - 3 * xi * ph[1] * ph[2] + eta * ph[1] ** 3
            geo.update(x=x, y=y, xi=xi, eta=eta, xd=(x1, x2, x3), S=shape_rows(sysm.modes.k, x, self.count))
        elif nc:
            geo.update(x=tw.sheave_x, y=tw.sheave_top, S=self.contact_rows)
        if cab.present:
            xp = min(cab.start + cab.speed * t, cab.span)
            geo["xp"], geo["Sc"] = xp, shape_rows(sysm.modes.k, np.array([xp]), self.L)[:, 0]
        return geo

    def directions(self, geo) -> np.ndarray:
        """d^i/dt^i of the input per unit force, shape (L, no, r)."""
        n, nc, L = self.n, self.nc, self.L
        D = np.zeros((L, self.no, self.r))
        if nc:
            S = geo["S"]
            D[0, :n, :nc] = S[0].T
            if self.rocker:
                x1, x2, x3 = geo["xd"]
                moving = [S[1] * x1[:, None], S[2] * (x1**2)[:, None] + S[1] * x2[:, None],
                          S[3] * (x1**3)[:, None] + 3 * S[2] * (x1 * x2)[:, None] + S[1] * x3[:, None]]
                levers = [geo["xi"], x1, x2, x3]
                for i in range(L):
                    if i:
                        D[i, :n, :nc] = moving[i - 1].T
                    D[i, n, :nc] = -levers[i]
            elif self.system.tower.kind == "sprung":
                D[0, self.extra, np.arange(nc)] = -1.0
        if self.osc and geo["on"]:
            v = self.system.cabin.speed
            D[:, :n, nc] = -geo["Sc"] * (v ** np.arange(L))[:, None]
            D[0, self.yc, nc] = 1.0
        return D

    def known(self, geo, pred) -> np.ndarray:
        """Inputs that hold no unknown force, and their derivatives, shape (L, no)."""
        cab, n, L = self.system.cabin, self.n, self.L
        K = self.gravity.copy()
        if cab.load == "force" and geo["on"]:
            K[:, :n] -= cab.weight * geo["Sc"] * (cab.speed ** np.arange(L))[:, None]
        if self.osc and geo["on"]:
            K[0, self.yc] = -cab.weight
        if self.rocker:  # weight moment beyond its linearisation at phi0
            p0, p1, p2, p3 = pred[:4, n] if len(pred) >= 4 else (*pred[:, n], *[0.0] * (4 - len(pred)))
            s, c, c0, mgd = math.sin(p0), math.cos(p0), math.cos(self.phi0), self.weight_moment
            rest = [mgd * (s - p0 * c0), mgd * (c - c0) * p1, mgd * ((c - c0) * p2 - s * p1**2),
                    mgd * ((c - c0) * p3 - 3 * s * p1 * p2 - c * p1**3)]
            K[:, n] += rest[:L]
        return K

    # -- force laws ---------------------------------------------------------------
    def penetration_data(self, geo, pred) -> np.ndarray:
        """alpha of p^(l) = alpha_l - R Q_l[:n] + beta Q_l[extra], shape (L + 2, nc)."""
        alpha = np.zeros((self.L + 2, self.nc))
        if not self.rocker:
            alpha[0] = geo["y"]
            return alpha
        n = self.n
        S, xi, eta, y = geo["S"], geo["xi"], geo["eta"], geo["y"]
        x1, x2, x3 = geo["xd"]
        ph = np.zeros(4)
        ph[: min(4, len(pred))] = pred[:4, n]
        T = np.zeros((4, n))
        T[: min(4, len(pred))] = pred[:4, :n]
        W = np.einsum("ajn,bn->abj", S[:4], T)  # W[a, b, j] = d^a/dx^a d^b/dt^b w at x_j
        w = [W[0, 0], W[0, 1] + W[1, 0] * x1,
             W[0, 2] + 2 * W[1, 1] * x1 + W[2, 0] * x1**2 + W[1, 0] * x2,
             W[0, 3] + 3 * W[1, 2] * x1 + 3 * W[2, 1] * x1**2 + W[3, 0] * x1**3 + 3 * W[1, 1] * x2
             + 3 * W[2, 0] * x1 * x2 + W[1, 0] * x3]
        yd = [y, xi * ph[1], xi * ph[2] - eta * ph[1] ** 2, xi * ph[3] - 3 * eta * ph[1] * ph[2] - xi * ph[1] ** 3]
        beta = xi + eta * W[1, 0]
        self.beta = beta
        for lv in range(min(4, self.L + 2)):
            alpha[lv] = yd[lv] - w[lv] - (-W[0, lv] + beta * ph[lv])
        return alpha

    def laws(self, geo, pred, base, gain=None):
        """Force laws at the step end, X = law0 + Lam X on the active rows.

        Returns law0 (L r), Lam (L r, L r) or None, and the penetration levels
        (pen_base (nc, L + 2), pen_gain (nc, L + 2, L r) or None).
        """
        L, r, n, nc = self.L, self.r, self.n, self.nc
        tw, cab = self.system.tower, self.system.cabin
        law0 = np.zeros((L, r))
        Lam = None if gain is None else np.zeros((L, r, gain.shape[-1]))
        pen_base = pen_gain = None
        if nc:
            R, ex = geo["S"][0], self.extra
            alpha = self.penetration_data(geo, pred)
            pen_base = alpha.T - R @ base[:, :n].T + self.beta[:, None] * base[:, ex].T
            k, c = tw.contact_stiffness, tw.contact_damping
            law0[:, :nc] = (k * pen_base[:, :L] + c * pen_base[:, 1:L + 1]).T
            if gain is not None:
                pen_gain = (-np.einsum("jn,knx->jkx", R, gain[:, :n]) +
                            self.beta[:, None, None] * gain[:, ex].transpose(1, 0, 2))
                Lam[:, :nc] = (k * pen_gain[:, :L] + c * pen_gain[:, 1:L + 1]).transpose(1, 0, 2)
        if self.osc and geo["on"]:
            Sc, ks = geo["Sc"], cab.stiffness
            law0[:, nc] = ks * (np.einsum("lik,ik->l", self.cabin_weights, Sc @ base[:, :n].T) - base[:L, self.yc])
            if gain is not None:
                obs = np.einsum("an,knx->akx", Sc, gain[:, :n])
                Lam[:, nc] = ks * (np.einsum("lik,ikx->lx", self.cabin_weights, obs) - gain[:L, self.yc])
        return law0.ravel(), None if Lam is None else Lam.reshape(L * r, -1), pen_base, pen_gain

    # -- the step -------------------------------------------------------------------
    def trial(self, t0, tau, q, v, U0, active, on: bool):
        """One step of length tau with the contact set held.

        Returns q1, v1, U1 (end inputs), F (L, r) force levels at the end (an
        inactive contact's would-be force at level 0) and P (L, nc) penetration levels.
        """
        L, r, nc = self.L, self.r, self.nc
        Pi, Pi_pred, H = self.tensors(tau)
        buf = self._buf
        buf[0], buf[1], buf[2:2 + L] = q, v, U0
        pred = np.einsum("kin,in->kn", Pi_pred, buf[: L + 2]) if self.rocker else None
        geo = self.geometry(t0 + tau, pred, on)
        D, K = self.directions(geo), self.known(geo, pred)
        buf[2 + L:] = K
        base = np.einsum("kin,in->kn", Pi, buf)
        gain = np.einsum("kmin,inr->knmr", H, D).reshape(L + 2, self.no, L * r)
        law0, Lam, pen_base, pen_gain = self.laws(geo, pred, base, gain)
        on = np.tile(active, L)
        if self.osc:
            on[nc::r] = geo["on"]
        if L * r:
            A = np.eye(L * r) - Lam * on[:, None] * on[None, :]
            X = np.linalg.solve(A, np.where(on, law0, 0.0))
        else:
            X = np.zeros(0)
        if not np.all(np.isfinite(X)):
            raise SolverError(f"modal integrator: non-finite point forces at t = {t0 + tau:.6g} s")
        F = X.reshape(L, r).copy()
        P = np.zeros((L, nc))
        if nc:
            F[0, :nc] = np.where(active[:nc], F[0, :nc], law0[:nc] + Lam[:nc] @ X)
            P = (pen_base[:, :L] + pen_gain[:, :L] @ X).T
        U1 = K + np.einsum("lim,imn->ln", self.B, np.einsum("inr,mr->imn", D, X.reshape(L, r)))
        return base[0] + gain[0] @ X, base[1] + gain[1] @ X, U1, F, P, geo["on"]


def data_at(mr: Marcher, t: float, q: np.ndarray, v: np.ndarray, active: np.ndarray | None = None):
    """Input, force and penetration levels at a known state: (U (L, no), active, F (L, r), P (L, nc)).

    Level l of the force laws needs the state derivatives up to l + 1, which need
    the input derivatives up to l - 1, so the levels follow one another. A second
    pass repeats it with the rocker geometry at the derivatives of the first.
    Without ``active`` the touching contacts (penetration > 0) are active.
    """
    L, r, no, nc = mr.L, mr.r, mr.no, mr.nc
    Q = np.zeros((L + 2, no))
    Q[0], Q[1] = q, v
    given = active is not None
    active = np.ones(r, bool) if active is None else active.copy()
    on = mr.system.cabin.present and t < mr.system.cabin.exit_time
    for _ in range(2):
        geo = mr.geometry(t, Q, on)
        D, K = mr.directions(geo), mr.known(geo, Q)
        if not given and nc:
            _, _, pen, _ = mr.laws(geo, Q, Q)
            active[:nc] = pen[:, 0] > 0
        if mr.osc:
            active[nc] = geo["on"]
        F, U = np.zeros((L, r)), np.zeros((L, no))
        for lv in range(L):
            law0, _, pen, _ = mr.laws(geo, Q, Q)
            F[lv] = np.where(active, law0.reshape(L, r)[lv], 0.0)
            U[lv] = K[lv] + sum(math.comb(lv, i) * D[i] @ F[lv - i] for i in range(lv + 1))
            Q[lv + 2] = (U[lv] - mr.damp * Q[lv + 1] - mr.stiff * Q[lv]) / mr.mass
    _, _, pen, _ = mr.laws(geo, Q, Q)
    P = pen[:, :L].T if nc else np.zeros((L, 0))
    return U, active, F, P


def _crossing(start: np.ndarray, end: np.ndarray, tau: float) -> float:
    """First zero in (0, tau] of the Hermite polynomial with the given end levels."""
    p = hermite_map(len(start), tau) @ np.concatenate([start, end])  # u(s) = sum p_j s^j / j!
    coeffs = p / np.array([math.factorial(j) for j in range(len(p))])
    roots = np.roots(coeffs[::-1]) if np.any(coeffs[1:]) else np.zeros(0)
    real = roots[np.abs(roots.imag) <= 1e-9 * tau].real
    inside = real[(real > 0) & (real <= tau * (1 + 1e-12))]
    if inside.size:
        return float(inside.min())
    return float(tau * start[0] / (start[0] - end[0])) if start[0] != end[0] else tau  # linear fallback


class _Run:
    """Mutable march state: time, state, inputs, force data, active set, counters."""

    def __init__(self, mr: Marcher, q, v):
        self.mr, self.t, self.q, self.v = mr, 0.0, q, v
        self.U, self.active, self.F, self.P = data_at(mr, 0.0, q, v)
        self.events, self.substeps = 0, 0

    def advance(self, t1: float, depth: int = 0) -> None:
        """Advance to t1, stopping where the cabin leaves and at every contact switch."""
        mr, nc, exit_time = self.mr, self.mr.nc, self.mr.system.cabin.exit_time
        on = mr.system.cabin.present and self.t < exit_time
        if on and exit_time < t1:  # leave the rope exactly at x = L
            self.advance(exit_time, depth)
            self.substeps += 1
            if self.t < t1:
                self.advance(t1, depth)
            return
        tau = t1 - self.t
        q1, v1, U1, F1, P1, _ = mr.trial(self.t, tau, self.q, self.v, self.U, self.active, on)
        act = self.active[:nc]
        lift = act & (F1[0, :nc] < 0)
        touch = ~act & (P1[0] > 0) & (F1[0, :nc] > 0)
        if not (lift.any() or touch.any()):
            self.t, self.q, self.v, self.U, self.F, self.P = t1, q1, v1, U1, F1, P1
            if on and t1 >= exit_time:  # the cabin has just left: inputs without it
                self.U, self.active, self.F, self.P = data_at(mr, t1, q1, v1, self.active)
            return
        if depth >= 8 or tau < 1e-9 * mr.h:  # chatter: switch here and go on
            self.active[:nc] = np.where(lift, False, np.where(touch, True, act))
            self.U, self.active, self.F, self.P = data_at(mr, self.t, self.q, self.v, self.active)
            self.events += 1
            self.advance(t1, depth + 1)
            return
        times = [(_crossing(self.F[:, j], F1[:, j], tau), j) for j in np.flatnonzero(lift)]
        times += [(_crossing(self.P[:, j], P1[:, j], tau), j) for j in np.flatnonzero(touch)]
        s, j = min(times)
        s = min(max(s, 0.0), tau)
        if s > 1e-12 * mr.h:
            q1, v1, U1, F1, P1, _ = mr.trial(self.t, s, self.q, self.v, self.U, self.active, on)
            self.t, self.q, self.v = self.t + s, q1, v1
            self.substeps += 1
        self.active[j] = not self.active[j]
        self.U, self.active, self.F, self.P = data_at(mr, self.t, self.q, self.v, self.active)
        self.events += 1
        if self.t < t1:
            self.advance(t1, depth + 1)


def run_modal(system: RopeSystem, y0: np.ndarray, t_out: np.ndarray, settings: GalerkinSettings,
              progress: Callable[[float], None] | None, levels: int = LEVELS) -> tuple[np.ndarray, dict[str, Any]]:
    """March with the fixed step output_step / ceil(output_step / galerkin.step)."""
    dt_out = float(t_out[1] - t_out[0]) if len(t_out) > 1 else float(t_out[0])
    sub = max(1, math.ceil(dt_out / settings.step - 1e-9))
    h = dt_out / sub
    phi0 = float(y0[system.n]) if system.tower.kind == "rocker" else 0.0
    mr = Marcher(system, h, levels, phi0)
    no = mr.no
    run = _Run(mr, y0[:no].copy(), y0[no:].copy())
    states = np.empty((len(t_out), 2 * no))
    states[0] = y0
    steps = (len(t_out) - 1) * sub
    for i in range(steps):
        held = run.q[mr.yc] if mr.osc else 0.0
        run.advance((i + 1) * h)
        if mr.osc and not (run.t < system.cabin.exit_time):
            run.q[mr.yc], run.v[mr.yc], run.U[:, mr.yc] = held, 0.0, 0.0  # the cabin has left
        if (i + 1) % sub == 0:
            states[(i + 1) // sub] = np.concatenate([run.q, run.v])
            if progress is not None and ((i + 1) // sub) % 200 == 0:
                progress(run.t)
    return states, {"steps": steps, "step_s": h, "hold_levels": levels, "order": 2 * levels,
                    "contact_events": run.events, "event_substeps": run.substeps}
