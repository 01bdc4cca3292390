"""The "modal" integrator: exact modal propagation with implicit point forces.

Every coordinate of the model is a scalar damped oscillator driven by an
input: each sine mode (M_n, C_n, K_n), each sprung sheave (m_s, 0, k_s), the
rocker (J, 0, 0) and the oscillator cabin (m, 0, 0). Over a fixed step h each
oscillator is propagated exactly for an input that varies linearly in time
between its values at the two ends of the step (first-order hold; exact
coefficients from the matrix exponential of the oscillator augmented by the
input ramp). Only the few point forces couple the oscillators: the contact
forces and the cabin's spring force at the end of the step solve a small
linear system (one row per force, an active set for the unilateral contacts),
so the scheme is implicit in the stiff coupling and costs O(N) per step.

Accuracy: second order in h (the hold is linear); the free modal dynamics
itself carries no time-step error. Approximations beyond the hold, both of
higher order in h: the rocker's contact geometry and its weight moment are
evaluated at the angle predicted with the previous step's forces (the
contact heights linearised about it), and the sliding term of the contact
rate (contact damping on the rocker only) is taken from the predicted state.
The cabin force enters from the first step end at or after the exit time as
zero (its modal projection vanishes at x = L anyway).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.linalg import expm

from galerkin.supports import rocker_points
from galerkin.system import RopeSystem
from validation.errors import SolverError
from validation.scenario import GalerkinSettings


def oscillators(system: RopeSystem) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, damping and stiffness of every coordinate [modes, supports, cabin]."""
    modes, tw = system.modes, system.tower
    mass, damp, stiff = [modes.mass], [modes.damping], [modes.stiffness]
    if tw.kind == "sprung":
        mass.append(np.full(tw.dofs, tw.sheave_mass))
        stiff.append(np.full(tw.dofs, tw.spring_stiffness))
    elif tw.kind == "rocker":
        mass.append(np.array([tw.inertia]))
        stiff.append(np.zeros(1))
    if system.cabin.dofs:
        mass.append(np.array([system.cabin.mass]))
        stiff.append(np.zeros(1))
    mass, stiff = np.concatenate(mass), np.concatenate(stiff)
    damp = np.concatenate([damp[0], np.zeros(len(mass) - len(damp[0]))])
    return mass, damp, stiff


def hold_coefficients(mass: np.ndarray, damp: np.ndarray, stiff: np.ndarray, h: float) -> np.ndarray:
    """Exact one-step coefficients under a linear input, shape (8, n).

    Rows: q1 = c0 q0 + c1 v0 + c2 u0 + c3 u1 and v1 = c4 q0 + c5 v0 + c6 u0 + c7 u1.
    """
    A = np.zeros((len(mass), 4, 4))
    A[:, 0, 1] = 1.0
    A[:, 1, 0], A[:, 1, 1], A[:, 1, 2] = -stiff / mass, -damp / mass, 1.0 / mass
    A[:, 2, 3] = 1.0
    E = expm(A * h)
    ramp_q, ramp_v = E[:, 0, 3] / h, E[:, 1, 3] / h  # input ramp s = (u1 - u0) / h
    return np.array([E[:, 0, 0], E[:, 0, 1], E[:, 0, 2] - ramp_q, ramp_q,
                     E[:, 1, 0], E[:, 1, 1], E[:, 1, 2] - ramp_v, ramp_v])


class _Stepper:
    """One fixed-step march; holds the per-run constants."""

    def __init__(self, system: RopeSystem, h: float):
        self.system, self.h = system, h
        self.n, self.nz = system.n, system.nz
        self.coef = hold_coefficients(*oscillators(system), h)
        tw, cab = system.tower, system.cabin
        self.nc = tw.sheaves
        self.tdofs = tw.dofs
        self.k, self.c = tw.contact_stiffness, tw.contact_damping
        self.size = self.n + self.nz
        self.known = np.zeros(self.size)
        self.known[: self.n] = system.modes.gravity_load
        if tw.kind != "rocker":
            self._fixed_geometry(tw.sheave_x, tw.sheave_top)
        self.osc = cab.load == "oscillator"

    def _fixed_geometry(self, x: np.ndarray, top: np.ndarray) -> None:
        tw, n = self.system.tower, self.n
        self.R = self.system.modes.shapes(x).reshape(-1, n)
        self.P = np.zeros((self.nc, self.size))
        self.P[:, :n] = -self.R
        self.alpha_p = np.array(top, dtype=float)
        if tw.kind == "sprung":
            self.P[:, n:n + self.nc] = np.eye(self.nc)
        self.alpha_rate = np.zeros(self.nc)
        self.lever = None

    def _rocker_geometry(self, phi: float, rate: float, T: np.ndarray) -> None:
        tw, n, modes = self.system.tower, self.n, self.system.modes
        x, y = rocker_points(tw, phi)
        self.R = modes.shapes(x)
        self.lever = x - tw.pivot[0]
        self.P = np.zeros((self.nc, self.size))
        self.P[:, :n] = -self.R
        self.P[:, n] = self.lever
        self.alpha_p = y - self.lever * phi
        xdot = -rate * (y - tw.pivot[1])
        self.alpha_rate = -(modes.slopes(x) @ T) * xdot
        self.known[n] = tw.total_mass * self.system.gravity * tw.axle_height * math.sin(phi)

    def columns(self, cabin_shape: np.ndarray | None) -> np.ndarray:
        """Input per unit force, shape (size, forces): contacts, then the cabin spring."""
        n, tw = self.n, self.system.tower
        B = np.zeros((self.size, self.nc + (cabin_shape is not None)))
        B[:n, : self.nc] = self.R.T
        if tw.kind == "sprung":
            B[n:n + self.nc, : self.nc] = -np.eye(self.nc)
        elif tw.kind == "rocker":
            B[n, : self.nc] = -self.lever
        if cabin_shape is not None:
            B[:n, -1] = -cabin_shape
            B[n + self.tdofs, -1] = 1.0
        return B

    def laws(self, cabin_shape: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(alpha, Lq, Lv): each force = alpha + Lq q1 + Lv v1 while active."""
        alpha = self.k * self.alpha_p + self.c * self.alpha_rate
        Lq, Lv = self.k * self.P, self.c * self.P
        if cabin_shape is None:
            return alpha, Lq, Lv
        row = np.zeros((1, self.size))
        row[0, : self.n] = cabin_shape
        row[0, self.n + self.tdofs] = -1.0
        ks = self.system.cabin.stiffness
        return np.append(alpha, 0.0), np.vstack([Lq, ks * row]), np.vstack([Lv, np.zeros((1, self.size))])


def run_modal(system: RopeSystem, y0: np.ndarray, t_out: np.ndarray, settings: GalerkinSettings,
              progress: Callable[[float], None] | None) -> tuple[np.ndarray, dict[str, Any]]:
    """March with the fixed step output_step / ceil(output_step / galerkin.step)."""
    dt_out = float(t_out[1] - t_out[0]) if len(t_out) > 1 else float(t_out[0])
    sub = max(1, math.ceil(dt_out / settings.step - 1e-9))
    h = dt_out / sub
    st = _Stepper(system, h)
    n, nz, size = st.n, st.nz, st.size
    cab, tw, g = system.cabin, system.tower, system.gravity
    steps = (len(t_out) - 1) * sub
    t_end = np.arange(1, steps + 1) * h
    on = (t_end < cab.exit_time) if cab.present else np.zeros(steps, bool)
    shapes = system.modes.shapes(np.minimum(cab.start + cab.speed * t_end, cab.span)) if cab.present else None
    c0, c1, c2, c3, c4, c5, c6, c7 = st.coef
    q, v = y0[:size].copy(), y0[size:].copy()
    states = np.empty((len(t_out), 2 * size))
    states[0] = y0
    # inputs and forces at t = 0 from the static state
    forces, u = _initial_inputs(st, system, q, v)
    iterations, worst = 0, 0
    for i in range(steps):
        cabin_shape = shapes[i] if on[i] else None
        if tw.kind == "rocker":
            phi_pred = c0[n] * q[n] + c1[n] * v[n] + (c2[n] + c3[n]) * u[n]
            rate_pred = c4[n] * q[n] + c5[n] * v[n] + (c6[n] + c7[n]) * u[n]
            base_T = c0[:n] * q[:n] + c1[:n] * v[:n] + (c2[:n] + c3[:n]) * u[:n]
            st._rocker_geometry(phi_pred, rate_pred, base_T)
        known = st.known.copy()
        if cab.load == "force" and on[i]:
            known[:n] -= cab.weight * shapes[i]
        if st.osc and on[i]:
            known[n + st.tdofs] = -cab.weight
        base_q = c0 * q + c1 * v + c2 * u + c3 * known
        base_v = c4 * q + c5 * v + c6 * u + c7 * known
        B = st.columns(cabin_shape if st.osc else None)
        alpha, Lq, Lv = st.laws(cabin_shape if st.osc else None)
        Bq, Bv = c3[:, None] * B, c7[:, None] * B
        law0 = alpha + Lq @ base_q + Lv @ base_v
        gain = Lq @ Bq + Lv @ Bv
        p0, pgain = st.alpha_p + st.P @ base_q, st.P @ Bq
        forces, count = _coupled_forces(law0, gain, p0, pgain, st.nc, forces)
        iterations += count
        worst = max(worst, count)
        held = q[n + st.tdofs] if st.osc else 0.0
        q = base_q + Bq @ forces
        v = base_v + Bv @ forces
        u = known + B @ forces
        if st.osc and not on[i]:  # the cabin has left: its coordinate stays put
            q[n + st.tdofs], v[n + st.tdofs] = held, 0.0
        if (i + 1) % sub == 0:
            states[(i + 1) // sub] = np.concatenate([q, v])
            if progress is not None and ((i + 1) // sub) % 200 == 0:
                progress(t_end[i])
    return states, {"steps": steps, "step_s": h, "active_set_solves": iterations, "max_active_set_iterations": worst}


def _initial_inputs(st: _Stepper, system: RopeSystem, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Point forces and oscillator inputs at t = 0."""
    n, tw, cab = st.n, system.tower, system.cabin
    T, z = q[:n], q[n:]
    x, y, phi, contact = system.contacts(T, z, v[:n], v[n:])
    if tw.kind == "rocker":
        st._rocker_geometry(z[0], v[n], T)
    on = cab.present and cab.on_rope(0.0)
    shape = system.modes.shapes(cab.start) if on else None
    known = st.known.copy()
    if cab.load == "force" and on:
        known[:n] -= cab.weight * shape
    forces = contact
    if st.osc:
        if on:
            known[n + st.tdofs] = -cab.weight
            forces = np.append(contact, cab.stiffness * (shape @ T - z[st.tdofs]))
        return forces, known + st.columns(shape if on else None) @ forces
    return forces, known + st.columns(None) @ forces


def _coupled_forces(law0, gain, p0, pgain, nc, guess) -> tuple[np.ndarray, int]:
    """Solve F = law0 + gain F on the active forces (contacts by active set)."""
    r = len(law0)
    active = np.ones(r, bool)
    active[:nc] = guess[:nc] > 0 if len(guess) >= nc else True
    for count in range(1, 2 ** nc + 3):
        forces = np.zeros(r)
        if active.any():
            idx = np.flatnonzero(active)
            forces[idx] = np.linalg.solve(np.eye(len(idx)) - gain[np.ix_(idx, idx)], law0[idx])
        law = law0 + gain @ forces
        p = p0 + pgain @ forces
        new = active.copy()
        new[:nc] = (p > 0) & (law[:nc] > 0)
        if np.array_equal(new, active):
            return forces, count
        active = new
    raise SolverError("modal integrator: the sheaves' contact set did not settle within one step")
