"""One step of the "modal" integrator (see galerkin.modal): the algebra of a step.

A :class:`Marcher` holds the per-run constants (oscillator table, the exact
propagators of each step length, the force-law matrix) and takes one step of
given length with the contact set held (:meth:`Marcher.trial`);
:func:`data_at` gives the input and force derivative levels at a known state
(the start of the run and after a contact switch).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.linalg.lapack import dgesv

from galerkin.holds import hermite_map, propagators
from galerkin.residual import compliance_levels, leibniz, string_stiffness
from galerkin.system import RopeSystem
from ropeway_spec.errors import SolverError


class Marcher:
    """Constants of one fixed-step run and the step itself.

    Arrays are oscillator-major: U (no, L) input levels, Q (no, L + 2) state
    derivative levels, D (no, L, r) input per unit force level, X (L r) the
    unknown force levels ordered level by level.
    """

    def __init__(self, system: RopeSystem, h: float, levels: int, phi0: float):
        if not 1 <= levels <= 4:
            raise ValueError("levels must be 1..4")
        self.system, self.h, self.L, self.phi0 = system, h, levels, phi0
        modes, tw, cab = system.modes, system.tower, system.cabin
        self.n, self.nz = system.n, system.nz
        self.no = self.n + self.nz
        self.nc, self.tdofs = tw.sheaves, tw.dofs
        self.osc = cab.load == "oscillator"
        self.inertial = cab.load == "mass"
        self.coupled = self.osc or self.inertial  # the cabin force is an unknown of the step
        self.r = self.nc + int(self.coupled)
        self.Lc = levels + 2 if self.inertial else levels  # x-derivatives of w needed under the cabin
        self.yc = self.n + self.tdofs
        self.rocker = tw.kind == "rocker"
        self.weight_moment = tw.total_mass * system.gravity * tw.axle_height
        self.mass, self.damp, self.stiff = self._oscillators()
        L, n, nc, r = levels, self.n, self.nc, self.r
        self.count = max(L, 4 if self.rocker else 1, self.Lc)
        self.kpow = modes.k ** np.arange(self.count)[:, None] * np.array([1, 1, -1, -1] * 2)[: self.count, None]
        self.quarter = np.array([0.0, np.pi / 2])[:, None, None]  # sin and cos in one call
        self.parity = np.arange(self.count) % 2
        self.gravity = np.zeros((self.no, L))
        self.gravity[:n, 0] = modes.gravity_load
        self.extra = {"sprung": n + np.arange(nc), "rocker": np.full(nc, n)}.get(tw.kind, np.zeros(nc, int))
        self.beta = np.ones(nc) if tw.kind == "sprung" else np.zeros(nc)
        self.D_fixed = np.zeros((self.no, L, r))
        if tw.kind == "sprung":
            self.D_fixed[self.extra, 0, np.arange(nc)] = -1.0
        self.frame = tw.frame_points.tolist() if self.rocker else []
        self._masks: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        self._law_matrix()
        if nc and not self.rocker:
            self.contact_S = self.shapes(tw.sheave_x)
            self.D_fixed[:n, 0, :nc] = self.contact_S[0].T
            self._O[:nc, :n] = -self.contact_S[0]
        self.B = np.zeros((L * L, L))  # U_l = sum_{i + m = l} binom(l, i) (D_i X_m)
        for lv in range(L):
            for i in range(lv + 1):
                self.B[i * L + lv - i, lv] = math.comb(lv, i)
        self.vpow = cab.speed ** np.arange(L)
        self._cache: dict[float, tuple[np.ndarray, ...]] = {}
        self._dense: dict[tuple[float, float], tuple[np.ndarray, ...]] = {}
        self._samples: dict[float, np.ndarray] = {}
        self._buf = np.zeros((self.no, 2 * L + 2))
        self._eye = np.eye(L * r)
        self._residual_constants()

    def _law_matrix(self) -> None:
        """A (L r, rows (L + 2)): every force level as a combination of observed levels.

        Observation rows: the contacts' penetrations (nc), the x-derivatives of w
        under the cabin (Lc), the cabin coordinate y_c (oscillator). The cabin
        laws use d^j/dt^j w(x_p(t), t) = sum_i binom(j, i) v^i (d^i/dx^i w)^(j - i)
        with j = l (spring) or l + 2 (inertia). ``law_alpha``: constant terms.
        """
        L, r, nc, cab, tw = self.L, self.r, self.nc, self.system.cabin, self.system.tower
        lv2 = L + 2
        self.nobs = nc + (self.Lc if cab.present else 0) + int(self.osc)
        A = np.zeros((L * r, self.nobs * lv2))
        self.law_alpha = np.zeros(L * r)
        k, c = tw.contact_stiffness, tw.contact_damping
        for lv in range(L):
            for j in range(nc):
                A[lv * r + j, j * lv2 + lv] = k
                A[lv * r + j, j * lv2 + lv + 1] = c
            if self.coupled:
                shift, scale = (2, cab.mass) if self.inertial else (0, cab.stiffness)
                jj = lv + shift
                for i in range(jj + 1):
                    A[lv * r + nc, (nc + i) * lv2 + jj - i] = scale * math.comb(jj, i) * cab.speed**i
                if self.osc:
                    A[lv * r + nc, (self.nobs - 1) * lv2 + lv] = -scale
        if self.inertial:
            self.law_alpha[nc] = cab.weight
        self.A_law = A
        self._O = np.zeros((self.nobs, self.no))
        if self.osc:
            self._O[-1, self.yc] = 1.0
        if nc:
            self._O[np.arange(nc), self.extra] = self.beta

    def _residual_constants(self) -> None:
        """Constants of the residual flexibility (galerkin.residual) at the point forces.

        Points: the contacts, then the cabin for the "force" (known weight) and
        "oscillator" (unknown X) loads; the "mass" cabin keeps the plain series.
        Its part of the point deflections' levels is W X + wk, entering the
        laws with ``coef`` (-k_c at a contact, F = k_c (y - w); +k_s at the
        cabin, F_c = k_s (w - y_c)); ``sign`` turns X into upward forces.
        """
        L, nc, r, cab = self.L, self.nc, self.r, self.system.cabin
        self.residual = self.system.residual and (nc + int(cab.load in ("force", "oscillator"))) > 0
        self.passes = np.zeros(0)
        if not self.residual:
            return
        self.cabin_point = cab.load in ("force", "oscillator")
        self.unknown_points = nc + int(self.osc)
        self.sign = np.array([1.0] * nc + [-1.0] * int(self.osc))
        self.coef = np.zeros(r)
        self.coef[:nc] = -self.system.tower.contact_stiffness
        if self.osc:
            self.coef[nc] = cab.stiffness
        self.coef_rows = np.tile(self.coef, L)
        self.leibniz = leibniz(L)
        self.inverse_string = 1.0 / string_stiffness(self.system.modes)
        self._Rx = np.zeros((L, r, r))
        self.level_shift = np.zeros((L, L, L))  # [m, l, l2] = binom(l, m) where l - l2 = m
        for m in range(L):
            for lv in range(m, L):
                self.level_shift[m, lv, lv - m] = math.comb(lv, m)
        self.level_shift_T = self.level_shift.reshape(L, L * L).T.copy()
        self.fixed_levels = np.zeros((L, nc))
        if nc and not self.rocker:
            self.fixed_levels[0] = self.system.tower.sheave_x
        self.cabin_levels = np.zeros((L, 1))
        self.cabin_levels[1:2] = cab.speed
        if self.cabin_point and cab.speed > 0:  # R(x_p, x_j) has a kink when the cabin passes contact j
            x = self.system.tower.sheave_x
            if self.rocker:  # the contacts at the static angle (refined in pass_time)
                x = np.array([self._rocker_x(self.phi0, fx, fy) for fx, fy in self.frame])
            t = (x - cab.start) / cab.speed
            self.passes = np.sort(t[(t > 0) & (t < cab.exit_time)])

    def _rocker_x(self, phi: float, fx: float, fy: float) -> float:
        return self.system.tower.pivot[0] + math.cos(phi) * fx - math.sin(phi) * fy

    def pass_time(self, t0: float, t1: float, q: np.ndarray, v: np.ndarray) -> float | None:
        """First time in (t0, t1) where the cabin passes a contact (a kink of R), or None.

        A rocker contact moves with the angle: its pass is the fixed point of
        t = (x_j(phi(t)) - x_start) / v_cabin with phi(t) = phi + phi' (t - t0).
        """
        if not self.passes.size:
            return None
        cab, tol = self.system.cabin, 1e-12 * self.h
        times = self.passes
        if self.rocker:
            near = [t for t in times if t0 - 10 * self.h < t < t1 + 10 * self.h]
            if not near:
                return None
            times = []
            for fx, fy in self.frame:
                t = t0
                for _ in range(4):
                    t = (self._rocker_x(q[self.n] + v[self.n] * (t - t0), fx, fy) - cab.start) / cab.speed
                times.append(t)
            times = np.array(times)
        inside = times[(times > t0 + tol) & (times < t1 - tol)]
        return float(inside.min()) if inside.size else None

    def residual_terms(self, geo, D, side: float):
        """(W (L r, L r), wk (L r), Rx (L, r, r), wk (L, r)) or None: the residual part of the
        point deflections' levels, W X + wk (see :meth:`_residual_constants`); ``side``: the
        limit taken where the cabin passes a contact (-1 at a step end, +1 at a start)."""
        if not self.residual:
            return None
        L, n, nc, r = self.L, self.n, self.nc, self.r
        levels = self.fixed_levels
        if self.rocker:
            x0 = [self.system.tower.pivot[0] + xi for xi in geo["xi"]]
            levels = np.array([x0, *geo["xd"]])[:L]
        rows = D[:n, :, :nc].transpose(1, 2, 0)
        if self.cabin_point:
            self.cabin_levels[0, 0] = min(self.system.cabin.start + self.system.cabin.speed * geo["t"],
                                          self.system.cabin.span)
            levels = np.concatenate([levels, self.cabin_levels], axis=1)
            rows = np.concatenate([rows, (geo["cabin_rows"] * self.vpow[:, None])[:, None, :]], axis=1)
        Rm = compliance_levels(levels, rows, self.system.modes, self.leibniz, side, rows * self.inverse_string)
        k = self.unknown_points
        Rx = self._Rx
        Rx[:, :k, :k] = Rm[:, :k, :k] * self.sign
        wk = np.zeros((L, r))
        if self.cabin_point and not self.osc and geo["on"]:  # the weight of a "force" cabin, -m g up
            wk[:, :nc] = -self.system.cabin.weight * Rm[:, :nc, nc]
        W = (self.level_shift_T @ Rx.reshape(L, r * r)).reshape(L, L, r, r).transpose(0, 2, 1, 3).reshape(L * r, L * r)
        return W, wk.ravel(), Rx, wk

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

    def shapes(self, x: np.ndarray) -> np.ndarray:
        """d^a/dx^a sin(k x) for a < count, shape (count, len(x), N)."""
        sin_cos = np.sin(np.multiply.outer(x, self.system.modes.k) + self.quarter)  # (2, len(x), N)
        return sin_cos[self.parity] * self.kpow[:, None, :]

    def tensors(self, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Pi, Pi_pred, H) for a step of length tau (cached; events need other lengths).

        Q[:, k](end) = sum_i Pi[:, k, i] * [q, v, U0_0.., U1_0..][:, i] for the
        derivative levels k = 0..L+1; Pi_pred the same with U1 extrapolated from
        U0; H[:, k L + m, i] weighs direction D_i in the gain of force level m.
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
        out = (np.ascontiguousarray(Pi.transpose(2, 0, 1)), np.ascontiguousarray(Pi_pred.transpose(2, 0, 1)),
               np.ascontiguousarray(H.transpose(3, 0, 1, 2).reshape(no, (L + 2) * L, L)))
        self._cache[tau] = out
        return out

    def dense(self, sigma: float, tau: float) -> np.ndarray:
        """C (no, 2, 2L + 2): [q, v](sigma) = C @ [q0, v0, U0, U1] inside a step of length tau (cached)."""
        key = (round(sigma, 12), round(tau, 12))  # output times drift by rounding only
        if key not in self._dense:
            if len(self._dense) > 64:
                self._dense.clear()
            E, Cq, Cv = propagators(self.mass, self.damp, self.stiff, sigma, self.L, span=tau)
            self._dense[key] = np.concatenate([np.array([[E[0], E[1]], [E[2], E[3]]]),
                                               np.array([Cq, Cv])], axis=1).transpose(2, 0, 1).copy()
        return self._dense[key]

    def samples(self, tau: float) -> np.ndarray:
        """Weights (15, 2L) of a Hermite polynomial's values at tau i / 16 from its end levels."""
        if tau not in self._samples:
            s = tau * np.arange(1, 16) / 16
            V = np.array([[si**m / math.factorial(m) for m in range(2 * self.L)] for si in s])
            self._samples[tau] = V @ hermite_map(self.L, tau)
        return self._samples[tau]

    def reach(self, tau: float) -> list[float]:
        """(tau / 2)^l / l! for the derivative levels l = 1..L-1."""
        return [(tau / 2) ** lv / math.factorial(lv) for lv in range(1, self.L)]

    # -- geometry, directions, known inputs ----------------------------------------------
    def geometry(self, t: float, pred: np.ndarray | None, on: bool) -> dict[str, Any]:
        """Contact points, their motion and the mode-shape rows there; the cabin's at time t.

        ``on``: whether the cabin loads the rope at t (a step ending at the exit
        time sees it on, its left limit; the next step starts without it).
        """
        tw, cab, nc, n = self.system.tower, self.system.cabin, self.nc, self.n
        geo: dict[str, Any] = {"on": on, "t": t}
        xp = [min(cab.start + cab.speed * t, cab.span)] if cab.present else []
        if self.rocker:
            ph = [0.0] * 4
            ph[: min(4, pred.shape[1])] = pred[n, :4].tolist()
            c, s = math.cos(ph[0]), math.sin(ph[0])
            xi = [c * fx - s * fy for fx, fy in self.frame]
            eta = [s * fx + c * fy for fx, fy in self.frame]
            p1, p2, p3 = ph[1], ph[2], ph[3]
            x1 = [-e * p1 for e in eta]
            x2 = [-e * p2 - x * p1 * p1 for x, e in zip(xi, eta)]
            x3 = [-e * p3 - 3 * x * p1 * p2 + e * p1**3 for x, e in zip(xi, eta)]
            S = self.shapes(np.array([tw.pivot[0] + x for x in xi] + xp))
            geo.update(y=[tw.pivot[1] + e for e in eta], xi=xi, eta=eta, xd=(x1, x2, x3), S=S[:, :nc], ph=ph)
            self._O[:nc, :n] = -S[0, :nc]
            if xp:
                self._O[nc:nc + self.Lc, :n] = S[: self.Lc, nc]
        else:
            geo.update(y=tw.sheave_top, S=self.contact_S if nc else None)
            if xp:
                self._O[nc:nc + self.Lc, :n] = self.shapes(np.array(xp))[: self.Lc, 0]
        geo["cabin_rows"] = self._O[nc:nc + self.L, :n]  # d^i/dx^i sin(k x_p), i < L
        return geo

    def directions(self, geo) -> np.ndarray:
        """d^i/dt^i of the input per unit force, shape (no, L, r)."""
        n, nc, L = self.n, self.nc, self.L
        D = self.D_fixed.copy()
        if self.rocker:
            S, (x1, x2, x3) = geo["S"], geo["xd"]
            # d^l/dt^l sin(k x(t)) = sum_a C[l, a] d^a/dx^a sin(k x), a = 1..3 (chain rule)
            C = np.array([[(a, 0.0, 0.0) for a in x1], [(b, a * a, 0.0) for a, b in zip(x1, x2)],
                          [(c, 3 * a * b, a**3) for a, b, c in zip(x1, x2, x3)]])  # [l, j, a]
            D[:n, 0, :nc] = S[0].T
            if L > 1:
                D[:n, 1:L, :nc] = np.einsum("lja,ajn->nlj", C[: L - 1], S[1:4])
            D[n, :, :nc] = -np.array([geo["xi"], x1, x2, x3][:L])
        if self.coupled and geo["on"]:
            D[:n, :, nc] = -(geo["cabin_rows"] * self.vpow[:, None]).T
            if self.osc:
                D[self.yc, 0, nc] = 1.0
        return D

    def known(self, geo, pred) -> np.ndarray:
        """Inputs that hold no unknown force, and their derivatives, shape (no, L)."""
        cab, n, L = self.system.cabin, self.n, self.L
        K = self.gravity.copy()
        if cab.load == "force" and geo["on"]:
            K[:n] -= cab.weight * (geo["cabin_rows"] * self.vpow[:, None]).T
        if self.osc and geo["on"]:
            K[self.yc, 0] = -cab.weight
        if self.rocker:  # weight moment beyond its linearisation at phi0
            p0, p1, p2, p3 = geo["ph"]
            s, c, c0, mgd = math.sin(p0), math.cos(p0), math.cos(self.phi0), self.weight_moment
            rest = [mgd * (s - p0 * c0), mgd * (c - c0) * p1, mgd * ((c - c0) * p2 - s * p1**2),
                    mgd * ((c - c0) * p3 - 3 * s * p1 * p2 - c * p1**3)]
            K[n] += rest[:L]
        return K

    # -- force laws ---------------------------------------------------------------
    def penetration_alpha(self, geo, pred) -> np.ndarray:
        """alpha of p^(l) = alpha_l - R Q_l[:n] + beta Q_l[extra], shape (nc, L + 2).

        On a rocker: the predicted p*^(l) minus its part linear in T^(l) and phi^(l).
        """
        L, n, nc = self.L, self.n, self.nc
        alpha = np.zeros((nc, L + 2))
        if not self.rocker:
            alpha[:, 0] = geo["y"]
            return alpha
        S, ph = geo["S"], geo["ph"]
        T = np.zeros((n, 4))
        T[:, : min(4, pred.shape[1])] = pred[:n, :4]
        Wall = (S[:4].reshape(4 * nc, n) @ T).reshape(4, nc, 4).tolist()  # [a][j][b]
        p0, p1, p2, p3 = ph
        beta, rest = [], []
        for j in range(nc):  # plain floats; the terms of w^(l) beyond W[0][l] = R . T^(l)
            W0, W1, W2, W3 = (Wall[a][j] for a in range(4))  # W_a[b] = d^a/dx^a d^b/dt^b w
            xi, eta, y = geo["xi"][j], geo["eta"][j], geo["y"][j]
            x1, x2, x3 = geo["xd"][0][j], geo["xd"][1][j], geo["xd"][2][j]
            b = xi + eta * W1[0]
            beta.append(b)
            rest.append([
                y - b * p0,  # p = y - w, linear part -W0[0] + b phi
                0.0,  # level 1 has no rest: x1 = -eta phi', y1 = xi phi'
                (xi * p2 - eta * p1 * p1) - (2 * W1[1] * x1 + W2[0] * x1 * x1 + W1[0] * x2) - b * p2,
                ((xi * p3 - 3 * eta * p1 * p2 - xi * p1**3)
                 - (3 * W1[2] * x1 + 3 * W2[1] * x1 * x1 + W3[0] * x1**3 + 3 * W1[1] * x2
                    + 3 * W2[0] * x1 * x2 + W1[0] * x3) - b * p3)])
        self.beta = np.array(beta)
        alpha[:, : min(4, L + 2)] = np.array(rest)[:, : min(4, L + 2)]
        return alpha

    def observation(self, geo, pred) -> tuple[np.ndarray, np.ndarray]:
        """(O, alpha): observed levels ob = O @ Q; penetration p^(l) = alpha_l + ob[j, l]."""
        nc, O = self.nc, self._O
        if not nc:
            return O, np.zeros((0, self.L + 2))
        alpha = self.penetration_alpha(geo, pred)
        if self.rocker:
            O[np.arange(nc), self.extra] = self.beta
        return O, alpha

    def laws(self, geo, pred, base, gain=None):
        """Force laws at the step end, X = law0 + Lam X on the active rows.

        ``base`` (no, L + 2) and ``gain`` (no, L + 2, L r): the end state levels
        Q = base + gain X. Returns law0 (L r), Lam (L r, L r) or None, and the
        penetration levels pen_base (nc, L + 2), pen_gain (nc, L + 2, L r) or None.
        """
        L, nc = self.L, self.nc
        O, alpha = self.observation(geo, pred)
        ob = O @ base
        ob[:nc] += alpha
        law0 = self.A_law @ ob.ravel() + self.law_alpha
        if gain is None:
            return law0, None, ob[:nc], None
        og = (O @ gain.reshape(self.no, -1)).reshape(self.nobs * (L + 2), -1)
        Lam = self.A_law @ og
        return law0, Lam, ob[:nc], og.reshape(self.nobs, L + 2, -1)[:nc]

    # -- the step -------------------------------------------------------------------
    def trial(self, t0, tau, q, v, U0, active, on: bool):
        """One step of length tau with the contact set held.

        Returns q1, v1, U1 (no, L) end inputs, F (L, r) force levels at the end
        (an inactive contact's would-be force at level 0) and P (L, nc) penetrations.
        """
        L, r, nc = self.L, self.r, self.nc
        Pi, Pi_pred, H = self._cache.get(tau) or self.tensors(tau)
        buf = self._buf
        buf[:, 0], buf[:, 1], buf[:, 2:2 + L] = q, v, U0
        pred = np.einsum("nki,ni->nk", Pi_pred, buf[:, : L + 2]) if self.rocker else None
        geo = self.geometry(t0 + tau, pred, on)
        D, K = self.directions(geo), self.known(geo, pred)
        buf[:, 2 + L:] = K
        base = np.einsum("nki,ni->nk", Pi, buf)
        gain = np.matmul(H, D).reshape(self.no, L + 2, L * r)
        law0, Lam, pen_base, pen_gain = self.laws(geo, pred, base, gain)
        res = self.residual_terms(geo, D, -1.0)
        if res is not None:  # the laws see the corrected point deflections
            Lam = Lam + self.coef_rows[:, None] * res[0]
            law0 = law0 + self.coef_rows * res[1]
        if L * r:
            rows_on, keep = self._mask(active, on)
            *_, X, info = dgesv(self._eye - Lam * keep, law0 * rows_on)  # LAPACK directly: a tiny system
            if info:
                raise SolverError(f"modal integrator: singular point-force system at t = {t0 + tau:.6g} s")
        else:
            X = np.zeros(0)
        if not math.isfinite(X.sum()):
            raise SolverError(f"modal integrator: non-finite point forces at t = {t0 + tau:.6g} s")
        F = X.reshape(L, r).copy()
        P = np.zeros((L, nc))
        if nc:
            if not active[:nc].all():  # an inactive contact's would-be force, for the switch test
                F[0, :nc] = np.where(active[:nc], F[0, :nc], law0[:nc] + Lam[:nc] @ X)
            P = (pen_base[:, :L] + pen_gain[:, :L] @ X).T
            if res is not None:
                P = P - (res[0] @ X + res[1]).reshape(L, r)[:, :nc]
        no = self.no
        U1 = K + (D.reshape(no * L, r) @ X.reshape(L, r).T).reshape(no, L * L) @ self.B
        Q1 = base + (gain.reshape(no * (L + 2), L * r) @ X).reshape(no, L + 2)
        return Q1[:, 0], Q1[:, 1], U1, F, P, on

    def _mask(self, active: np.ndarray, on: bool) -> tuple[np.ndarray, np.ndarray]:
        """Row mask and 2-D mask of the active force levels (cached per contact set)."""
        key = (*active.tolist(), on)
        if key not in self._masks:
            rows = np.tile(active, self.L).astype(float)
            if self.coupled:
                rows[self.nc::self.r] = float(on)
            self._masks[key] = rows, np.outer(rows, rows)
        return self._masks[key]


def data_at(mr: Marcher, t: float, q: np.ndarray, v: np.ndarray, active: np.ndarray | None = None):
    """Input, force and penetration levels at a known state: (U (no, L), active, F (L, r), P (L, nc)).

    Level l of the force laws needs the state derivatives up to l + 1, which need
    the input derivatives up to l - 1, so the levels follow one another. A second
    pass repeats it with the rocker geometry at the derivatives of the first.
    Without ``active`` the touching contacts (penetration > 0) are active.
    """
    L, r, no, nc = mr.L, mr.r, mr.no, mr.nc
    Q = np.zeros((no, L + 2))
    Q[:, 0], Q[:, 1] = q, v
    given = active is not None
    active = np.ones(r, bool) if active is None else active.copy()
    on = mr.system.cabin.present and t < mr.system.cabin.exit_time
    for _ in range(2):
        geo = mr.geometry(t, Q, on)
        D, K = mr.directions(geo), mr.known(geo, Q)
        res = mr.residual_terms(geo, D, 1.0)
        if not given and nc:
            _, _, pen, _ = mr.laws(geo, Q, Q)
            active[:nc] = pen[:, 0] > 0
        if mr.coupled:
            active[nc] = on
        F, U = np.zeros((L, r)), np.zeros((no, L))
        for lv in range(L):
            U[:, lv] = K[:, lv] + sum(math.comb(lv, i) * D[:, i] @ F[lv - i] for i in range(1, lv + 1))
            Q[:, lv + 2] = (U[:, lv] - mr.damp * Q[:, lv + 1] - mr.stiff * Q[:, lv]) / mr.mass
            law0, _, pen, _ = mr.laws(geo, Q, Q)
            F[lv] = np.where(active, law0.reshape(L, r)[lv], 0.0)
            if res is not None:  # corrected deflections: this level's forces solve a small system
                _, _, Rx, wk = res
                lower = wk[lv] + sum(math.comb(lv, m) * Rx[m] @ F[lv - m] for m in range(1, lv + 1))
                on_coef = mr.coef * active
                F[lv] = np.linalg.solve(np.eye(r) - on_coef[:, None] * Rx[0], F[lv] + on_coef * lower)
            if mr.inertial and on:  # the inertia sees this level's forces through the acceleration
                F[lv, nc] = 0.0
                Q[:, lv + 2] += (D[:, 0] @ F[lv]) / mr.mass
                a = mr.laws(geo, Q, Q)[0].reshape(L, r)[lv, nc]
                b = mr.system.cabin.mass * float(geo["cabin_rows"][0] @ (D[: mr.n, 0, nc] / mr.mass[: mr.n]))
                F[lv, nc] = a / (1.0 - b)  # F = a + b F
            U[:, lv] += D[:, 0] @ F[lv]
            Q[:, lv + 2] = (U[:, lv] - mr.damp * Q[:, lv + 1] - mr.stiff * Q[:, lv]) / mr.mass
    _, _, pen, _ = mr.laws(geo, Q, Q)
    P = pen[:, :L].T if nc else np.zeros((L, 0))
    if nc and res is not None:
        P = P - (res[0] @ F.ravel() + res[1]).reshape(L, r)[:, :nc]
    return U, active, F, P
