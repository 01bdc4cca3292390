"""The "modal" integrator: exact oscillator propagation, Hermite hold on the point forces.

Every coordinate is a scalar oscillator m q'' + c q' + k q = u(t): each sine
mode (M_n, C_n, K_n), each sprung sheave (m_s, 0, k_s), the rocker (J, 0,
-m_tot g d cos phi_0: its weight moment linearised at the static angle) and
the oscillator cabin (m, 0, 0). Only the point forces couple them. Over a
fixed step h each oscillator is propagated exactly (galerkin.holds) for an
input equal to the Hermite interpolant of u and its first L - 1 time
derivatives at both step ends (L = ``LEVELS`` = 4: order 2L = 8 in h; the
free modal dynamics carries no step error at all). The point forces (sheave
contacts, the cabin spring or the cabin's inertia m (g + d^2 w_p/dt^2)) and
their first L - 1 derivatives at the step end are the unknowns of one small
linear system (their laws and the time derivatives of the laws, which follow
from the oscillator equations), so the stiff coupling is implicit and a step
costs O(N L^2 r) for r point forces. A contact that opens or closes inside a
step is located on the Hermite polynomial of its force or penetration and the
step is split there; the cabin's exit at x = L splits a step too. Outputs
inside a step come from the same exact propagation over part of it (dense
output), so the step may be longer than the output step.

The step is the largest whole multiple or fraction of the output step below
galerkin.step and below STEP_TIMES_COUPLING_FREQUENCY / omega_c, omega_c the
frequency of the stiffest point spring against the rope's point mass mu L / N
(:func:`coupling_frequency`): that coupling, not the modes, limits h.

Approximations beyond the hold, of higher order in the prediction error: the
rocker's contact geometry (positions, levers, sliding terms) and the
nonlinear rest of its weight moment are taken at the end-of-step state
predicted from the derivatives at the step start, the contact heights
linearised in the angle (with contact damping on a rocker, the fourth time
derivative of the penetration keeps its linear part only).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from galerkin.holds import hermite_map
from galerkin.marcher import Marcher, data_at
from galerkin.system import RopeSystem
from galerkin.settings import GalerkinSettings

#: Derivatives of each point force carried at the step ends (order 2 LEVELS).
LEVELS = 4
#: Contact switches located within one step; beyond, the step is taken as it is.
MAX_SWITCHES_PER_STEP = 8


def _crossing(start: np.ndarray, end: np.ndarray, tau: float) -> float:
    """First zero in (0, tau) of the Hermite polynomial with the given end levels (tau if none)."""
    p = hermite_map(len(start), tau) @ np.concatenate([start, end])  # u(s) = sum p_j s^j / j!
    coeffs = p / np.array([math.factorial(j) for j in range(len(p))])
    roots = np.roots(coeffs[::-1]) if np.any(coeffs[1:]) else np.zeros(0)
    real = roots[np.abs(roots.imag) <= 1e-9 * tau].real
    inside = real[(real > 1e-7 * tau) & (real < tau * (1 - 1e-12))]  # a just-switched contact starts at 0
    return float(inside.min()) if inside.size else tau


def _switch_time(start: np.ndarray, end: np.ndarray, tau: float) -> float:
    """Where a force or penetration changes sign within a step: first interior zero, else linear."""
    s = _crossing(start, end, tau)
    if s < tau or start[0] == end[0]:
        return s
    return float(min(max(tau * start[0] / (start[0] - end[0]), 0.0), tau))


class _Run:
    """Mutable march state: time, state, inputs, force data, active set, counters.

    ``segments`` holds every accepted piece of the current step, (t0, tau, q0,
    v0, U0, U1), for the outputs that fall inside it.
    """

    def __init__(self, mr: Marcher, q, v):
        self.mr, self.t, self.q, self.v = mr, 0.0, q, v
        self.U, self.active, self.F, self.P = data_at(mr, 0.0, q, v)
        self.events, self.substeps, self.chattered = 0, 0, 0
        self.segments: list[tuple] = []

    def _accept(self, tau, q1, v1, U1, F1, P1, t1=None) -> None:
        self.segments.append((self.t, tau, self.q, self.v, self.U, U1))
        self.t = self.t + tau if t1 is None else t1
        self.q, self.v, self.U, self.F, self.P = q1, v1, U1, F1, P1

    def _switches(self, tau, F1, P1) -> tuple[np.ndarray, np.ndarray]:
        """Contacts that open (force < 0) or close (penetration > 0) inside or at the end of the step.

        Inside the step the Hermite polynomial is sampled (at tau / 16 spacing)
        only where its end values are not safely clear of zero (four times the
        Taylor reach of its derivative levels over half a step).
        """
        nc = self.mr.nc
        act = self.active[:nc]
        lift = act & (F1[0, :nc] < 0)
        touch = ~act & (P1[0] > 0) & (F1[0, :nc] > 0)
        f0, f1, p0, p1 = self.F[:, :nc].T.tolist(), F1[:, :nc].T.tolist(), self.P.T.tolist(), P1.T.tolist()
        reach = self.mr.reach(tau)
        for j, on in enumerate(act.tolist()):  # plain floats: a handful of numbers per contact
            if lift[j] or touch[j]:
                continue
            g0, g1 = (f0[j], f1[j]) if on else ([-x for x in p0[j]], [-x for x in p1[j]])
            bound = sum(r * max(abs(a), abs(b)) for r, a, b in zip(reach, g0[1:], g1[1:]))
            if min(g0[0], g1[0]) <= 4.0 * bound and (self.mr.samples(tau) @ np.array(g0 + g1) <= 0).any():
                lift[j], touch[j] = on, not on
        return lift, touch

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
        passing = mr.pass_time(self.t, t1, self.q, self.v)
        if passing is not None:  # the cabin passes a contact: R's kink is a step end (galerkin.residual)
            self.advance(passing, depth)
            self.substeps += 1
            self.U, self.active, self.F, self.P = data_at(mr, self.t, self.q, self.v, self.active)
            if self.t < t1:
                self.advance(t1, depth)
            return
        tau = t1 - self.t
        if abs(tau - mr.h) <= 1e-9 * mr.h:  # a plain step: the cached propagators of h
            tau = mr.h
        q1, v1, U1, F1, P1, _ = mr.trial(self.t, tau, self.q, self.v, self.U, self.active, on)
        lift, touch = self._switches(tau, F1, P1) if nc else (np.zeros(0, bool), np.zeros(0, bool))
        chatter = depth >= MAX_SWITCHES_PER_STEP or tau < 1e-9 * mr.h
        if not (lift.any() or touch.any()) or chatter:
            self._accept(tau, q1, v1, U1, F1, P1, t1)
            if chatter:  # take the contact set of the step end as it is (counted)
                self.chattered += 1
                self.active[:nc] = (P1[0] > 0) & (F1[0, :nc] > 0)
            if chatter or (on and t1 >= exit_time):  # the cabin may have just left: inputs without it
                self.U, self.active, self.F, self.P = data_at(mr, t1, q1, v1, self.active)
            return
        times = [(_switch_time(self.F[:, j], F1[:, j], tau), j) for j in np.flatnonzero(lift)]
        times += [(_switch_time(self.P[:, j], P1[:, j], tau), j) for j in np.flatnonzero(touch)]
        s, j = min(times)
        s = min(max(s, 0.0), tau)
        if s > 1e-12 * mr.h:
            q1, v1, U1, F1, P1, _ = mr.trial(self.t, s, self.q, self.v, self.U, self.active, on)
            self._accept(s, q1, v1, U1, F1, P1)
            self.substeps += 1
        self.active[j] = not self.active[j]
        self.U, self.active, self.F, self.P = data_at(mr, self.t, self.q, self.v, self.active)
        self.events += 1
        if self.t < t1:
            self.advance(t1, depth + 1)

    def state_at(self, t: float) -> np.ndarray:
        """[q, v] at a time inside the step just taken (exact at segment ends, dense inside)."""
        for t0, tau, q0, v0, U0, U1 in self.segments:
            if t <= t0 + tau * (1 + 1e-12):
                sigma = t - t0
                if abs(sigma - tau) <= 1e-12 * tau:  # a segment end is the next one's start
                    continue
                if abs(sigma) <= 1e-12 * tau:
                    return np.concatenate([q0, v0])
                C = self.mr.dense(sigma, tau)
                qv = np.einsum("nkd,nd->kn", C, np.column_stack([q0, v0, U0, U1]))
                return qv.ravel()
        return np.concatenate([self.q, self.v])


#: Largest h * omega_c for the stiffest point coupling: at 1.3 the order-8 hold
#: still agrees with solve_ivp at rtol 1e-6 on the reference scenario, at 1.9 it
#: is twenty times worse (tests/galerkin/test_modal.py, the report's numbers).
STEP_TIMES_COUPLING_FREQUENCY = 1.3


def coupling_frequency(system: RopeSystem) -> float:
    """Frequency of the stiffest point spring between the rope and a body, rad/s.

    A point of N sine modes carries the rope mass mu L / N; a contact or the
    cabin suspension of stiffness k against it (and the sheave or cabin mass
    on its other side) oscillates at sqrt(k (N / (mu L) + 1 / m_other)).
    """
    modes, tw, cab = system.modes, system.tower, system.cabin
    inverse_point = float(np.sum(1.0 / modes.mass)) / 2.0  # sum sin^2 / M_n, sin^2 ~ 1/2 on average
    springs = []
    if tw.kind != "none":
        other = 1.0 / tw.sheave_mass if tw.kind == "sprung" else 0.0
        springs.append(tw.contact_stiffness * (inverse_point + other))
    if cab.load == "oscillator":
        springs.append(cab.stiffness * (inverse_point + 1.0 / cab.mass))
    return math.sqrt(max(springs)) if springs else 0.0


def step_length(settings: GalerkinSettings, dt_out: float, system: RopeSystem) -> float:
    """The fixed step: the largest whole multiple or fraction of the output step
    not above galerkin.step nor STEP_TIMES_COUPLING_FREQUENCY / omega_c."""
    omega = coupling_frequency(system)
    target = min(settings.step, STEP_TIMES_COUPLING_FREQUENCY / omega if omega > 0 else math.inf)
    if target >= dt_out:
        return dt_out * math.floor(target / dt_out + 1e-9)
    return dt_out / math.ceil(dt_out / target - 1e-9)


def run_modal(system: RopeSystem, y0: np.ndarray, t_out: np.ndarray, settings: GalerkinSettings,
              progress: Callable[[float], None] | None, levels: int = LEVELS) -> tuple[np.ndarray, dict[str, Any]]:
    """March with the fixed step of :func:`step_length`; outputs inside a step by dense output."""
    dt_out = float(t_out[1] - t_out[0]) if len(t_out) > 1 else float(t_out[0])
    h = step_length(settings, dt_out, system)
    phi0 = float(y0[system.n]) if system.tower.kind == "rocker" else 0.0
    mr = Marcher(system, h, levels, phi0)
    no = mr.no
    run = _Run(mr, y0[:no].copy(), y0[no:].copy())
    states = np.empty((len(t_out), 2 * no))
    states[0] = y0
    t_end, k, steps = float(t_out[-1]), 1, 0
    held = run.q[mr.yc] if mr.osc else 0.0
    deferred: dict[float, list[tuple]] = {}  # dense outputs inside plain steps, done in one batch
    while k < len(t_out):
        run.segments = []
        run.advance(min((steps + 1) * h, t_end))
        steps += 1
        left = mr.osc and not (run.t < system.cabin.exit_time)
        if left:  # the cabin has left: its coordinate stays put
            run.q[mr.yc], run.v[mr.yc], run.U[mr.yc] = held, 0.0, 0.0
        else:
            held = run.q[mr.yc] if mr.osc else 0.0
        plain = len(run.segments) == 1 and run.segments[0][1] == h
        while k < len(t_out) and t_out[k] <= run.t + 1e-9 * h:
            sigma = float(t_out[k]) - run.segments[0][0] if plain else 0.0
            if plain and sigma < h * (1 - 1e-9):
                deferred.setdefault(round(sigma, 12), []).append((k, *run.segments[0][2:]))
            else:
                states[k] = run.state_at(float(t_out[k]))
            k += 1
        if progress is not None and steps % 200 == 0:
            progress(run.t)
    for sigma, items in deferred.items():
        index, q0, v0, U0, U1 = (np.array(part) for part in zip(*items))
        data = np.concatenate([q0[..., None], v0[..., None], U0, U1], axis=2)  # (outputs, no, 2L + 2)
        states[index] = np.einsum("nkd,snd->skn", mr.dense(sigma, h), data).reshape(len(items), 2 * no)
    if mr.osc:  # after the exit the cabin coordinate is the frozen value
        after = t_out >= system.cabin.exit_time
        states[after, mr.yc], states[after, no + mr.yc] = held, 0.0
    return states, {"steps": steps, "step_s": h, "hold_levels": levels, "order": 2 * levels,
                    "contact_events": run.events, "event_substeps": run.substeps,
                    "unresolved_switch_steps": run.chattered}
