"""The "modal" integrator: exact oscillator propagation, Hermite hold on the point forces.

Every coordinate is a scalar oscillator m q'' + c q' + k q = u(t): each sine
mode (M_n, C_n, K_n), each sprung sheave (m_s, 0, k_s), the rocker (J, c_pivot,
-m_tot g d cos phi_0: its weight moment linearised at the static angle) and
the cabin's own coordinate y_c (m, 0, 0: the oscillator, the tail mass).
Only the point forces couple them. Over a
fixed step h each oscillator is propagated exactly (galerkin.holds) for an
input equal to the Hermite interpolant of u and its first L - 1 time
derivatives at both step ends (L = ``LEVELS`` = 4: order 2L = 8 in h; the
free modal dynamics carries no step error at all). The point forces (sheave
contacts, the cabin spring, the tail mass's law R F = y_c - w_N, or the
plain-series mass's inertia m (g + d^2 w_p/dt^2)) and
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
(:func:`coupling_frequency`; for the mass cabin its tail, about the highest
mode's frequency): that coupling, not the modes, limits h.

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
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from galerkin.contact import presses
from galerkin.holds import hermite_map
from galerkin.marcher import (
    Levels,
    Operators,
    Propagation,
    StepEnd,
    active_rows,
    build_operators,
    build_propagation,
    dense_propagation,
    levels_at,
    pass_time,
    step,
)
from galerkin.settings import GalerkinSettings
from galerkin.system import RopeSystem
from ropeway_spec.errors import SolverError

#: Derivatives of each point force carried at the step ends (order 2 LEVELS).
LEVELS = 4
#: Contact switches located within one step; beyond, the step is taken as it is.
MAX_SWITCHES_PER_STEP = 8
#: Propagators kept per step length (events need other lengths; the plain step's stays).
CACHE_SIZE = 64


class Tables:
    """Memo of the step-length dependent tables of one run (propagators, dense output, samples)."""

    def __init__(self, ops: Operators):
        self.ops = ops
        self.steps: dict[float, Propagation] = {}
        self.dense: dict[tuple[float, float], np.ndarray] = {}
        self.samples: dict[float, np.ndarray] = {}
        self.masks: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        self.arrays: dict[float, tuple] = {}

    def propagation(self, tau: float) -> Propagation:
        """:func:`galerkin.marcher.build_propagation` of a step of length tau, s."""
        if tau not in self.steps:
            if len(self.steps) > CACHE_SIZE:
                self.steps = {key: val for key, val in self.steps.items() if key == self.ops.step}
            self.steps[tau] = build_propagation(self.ops, tau)
        return self.steps[tau]

    def compiled_propagation(self, tau: float) -> tuple:
        """:func:`galerkin.kernel.propagation_arrays` of a step of length tau, s (the plain step's and every
        split step's in a compiled run)."""
        from galerkin import kernel

        if tau not in self.arrays:
            if len(self.arrays) > CACHE_SIZE:
                self.arrays.clear()
            self.arrays[tau] = kernel.propagation_arrays(self.ops, tau)
        return self.arrays[tau]

    def dense_output(self, sigma: float, tau: float) -> np.ndarray:
        """:func:`galerkin.marcher.dense_propagation` at sigma inside a step of length tau, s."""
        key = (round(sigma, 12), round(tau, 12))  # output times drift by rounding only
        if key not in self.dense:
            if len(self.dense) > CACHE_SIZE:
                self.dense.clear()
            self.dense[key] = dense_propagation(self.ops, sigma, tau)
        return self.dense[key]

    def sample_weights(self, tau: float) -> np.ndarray:
        """Weights (15, 2L) of a Hermite polynomial's values at tau i / 16 from its end levels."""
        if tau not in self.samples:
            L = self.ops.layout.levels
            s = tau * np.arange(1, 16) / 16
            V = np.array([[si**m / math.factorial(m) for m in range(2 * L)] for si in s])
            self.samples[tau] = V @ hermite_map(L, tau)
        return self.samples[tau]

    def active_masks(self, active: np.ndarray, on: bool) -> tuple[np.ndarray, np.ndarray]:
        """:func:`galerkin.marcher.active_rows`, kept per contact set."""
        key = (*active.tolist(), on)
        if key not in self.masks:
            self.masks[key] = active_rows(self.ops, active, on)
        return self.masks[key]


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


def _reach(tau: float, levels: int) -> list[float]:
    """(tau / 2)^l / l! for the derivative levels l = 1..L-1."""
    return [(tau / 2) ** lv / math.factorial(lv) for lv in range(1, levels)]


@dataclass
class Segment:
    """An accepted piece of the current step, for the outputs that fall inside it."""

    t0: float
    """Start, s."""
    tau: float
    """Length, s."""
    q: np.ndarray
    """(no,) start coordinates."""
    v: np.ndarray
    """(no,) start rates."""
    inputs_start: np.ndarray
    """(no, L) input levels at the start."""
    inputs_end: np.ndarray
    """(no, L) input levels at the end."""


@dataclass
class March:
    """The mutable march state: time, state, input and force levels, active set, counters."""

    ops: Operators
    tables: Tables
    t: float
    """Time, s."""
    q: np.ndarray
    """(no,) coordinates."""
    v: np.ndarray
    """(no,) rates."""
    inputs: np.ndarray
    """(no, L) input levels."""
    active: np.ndarray
    """(r,) laws in force."""
    forces: np.ndarray
    """(L, r) force levels, N/s^l."""
    penetrations: np.ndarray
    """(L, nc) penetration levels, m/s^l."""
    events: int = 0
    """Contact switches located."""
    substeps: int = 0
    """Extra step pieces (switches, the cabin's exit, its passes of a contact)."""
    chattered: int = 0
    """Steps that took their end contact set as it was (MAX_SWITCHES_PER_STEP reached)."""
    segments: list[Segment] = field(default_factory=list)
    """The accepted pieces of the current step."""
    compiled: Any = None
    """The compiled loop's plan (galerkin.kernel.Plan): the pieces of special steps and the levels
    at a known state are then compiled too; None: numpy (galerkin.marcher) throughout."""


def start_march(
    ops: Operators, q: np.ndarray, v: np.ndarray, tables: Tables | None = None, compiled: Any = None
) -> March:
    """The march at t = 0 from the state q, v (no,); ``compiled``: the compiled loop's plan (or None)."""
    lv = _levels(ops, compiled, 0.0, q, v, None)
    return March(
        ops=ops,
        tables=tables if tables is not None else Tables(ops),
        t=0.0,
        q=q,
        v=v,
        inputs=lv.inputs,
        active=lv.active,
        forces=lv.forces,
        penetrations=lv.penetrations,
        compiled=compiled,
    )


def _levels(ops: Operators, compiled: Any, t: float, q: np.ndarray, v: np.ndarray, active: np.ndarray | None) -> Levels:
    """The levels at a known state (galerkin.marcher.levels_at, or its compiled twin with a plan)."""
    if compiled is None:
        return levels_at(ops, t, q, v, active)
    from galerkin import kernel

    inputs, act, forces, pens = kernel.known_levels(compiled.constants, t, ops.system.cabin.exit_time, q, v, active)
    return Levels(inputs=inputs, active=act, forces=forces, penetrations=pens)


def _restart(run: March, levels: Levels) -> None:
    """Take the levels of a known state (after a switch, a pass or the cabin's exit)."""
    run.inputs, run.active, run.forces, run.penetrations = (
        levels.inputs,
        levels.active,
        levels.forces,
        levels.penetrations,
    )


def _trial(run: March, tau: float, on: bool) -> StepEnd:
    """One step of length tau (s) from the march state with its contact set held."""
    if run.compiled is not None:
        from galerkin import kernel

        arrays = run.tables.compiled_propagation(tau)
        q1, v1, U1, F, P, ok = kernel.trial_step(
            run.compiled.constants, arrays, run.t, tau, run.q, run.v, run.inputs, run.active, on
        )
        if not ok:
            raise SolverError(f"modal integrator: singular or non-finite point-force system at t = {run.t + tau:.6g} s")
        return StepEnd(q=q1, v=v1, inputs=U1, forces=F, penetrations=P)
    return step(
        run.ops,
        run.tables.propagation(tau),
        run.t,
        run.q,
        run.v,
        run.inputs,
        run.active,
        on,
        run.tables.active_masks(run.active, on),
    )


def _accept(run: March, tau: float, end: StepEnd, t1: float | None = None) -> None:
    run.segments.append(Segment(run.t, tau, run.q, run.v, run.inputs, end.inputs))
    run.t = run.t + tau if t1 is None else t1
    run.q, run.v, run.inputs, run.forces, run.penetrations = end.q, end.v, end.inputs, end.forces, end.penetrations


def _switches(run: March, tau: float, end: StepEnd) -> tuple[np.ndarray, np.ndarray]:
    """Contacts that open (force < 0) or close (penetration > 0 with a pushing law) in or at the end of a step.

    Inside the step the Hermite polynomial is sampled (at tau / 16 spacing)
    only where its end values are not safely clear of zero (four times the
    Taylor reach of its derivative levels over half a step).
    """
    nc = run.ops.layout.contacts
    F1, P1 = end.forces, end.penetrations
    act = run.active[:nc]
    lift = act & (F1[0, :nc] < 0)
    touch = ~act & presses(P1[0], F1[0, :nc])
    f0, f1, p0, p1 = run.forces[:, :nc].T.tolist(), F1[:, :nc].T.tolist(), run.penetrations.T.tolist(), P1.T.tolist()
    reach = _reach(tau, run.ops.layout.levels)
    for j, on in enumerate(act.tolist()):  # plain floats: a handful of numbers per contact
        if lift[j] or touch[j]:
            continue
        g0, g1 = (f0[j], f1[j]) if on else ([-x for x in p0[j]], [-x for x in p1[j]])
        bound = sum(r * max(abs(a), abs(b)) for r, a, b in zip(reach, g0[1:], g1[1:]))
        if min(g0[0], g1[0]) <= 4.0 * bound and (run.tables.sample_weights(tau) @ np.array(g0 + g1) <= 0).any():
            lift[j], touch[j] = on, not on
    return lift, touch


def advance(run: March, t1: float, depth: int = 0) -> None:
    """Advance to t1 (s), stopping where the cabin leaves and at every contact switch."""
    ops = run.ops
    nc, h, exit_time = ops.layout.contacts, ops.step, ops.system.cabin.exit_time
    on = ops.layout.cabin_present and run.t < exit_time
    if on and exit_time < t1:  # leave the rope exactly at x = L
        advance(run, exit_time, depth)
        run.substeps += 1
        if run.t < t1:
            advance(run, t1, depth)
        return
    passing = pass_time(ops, run.t, t1, run.q, run.v)
    if passing is not None:  # the cabin passes a contact: R's kink is a step end (galerkin.residual)
        advance(run, passing, depth)
        run.substeps += 1
        _restart(run, _levels(ops, run.compiled, run.t, run.q, run.v, run.active))
        if run.t < t1:
            advance(run, t1, depth)
        return
    tau = t1 - run.t
    if abs(tau - h) <= 1e-9 * h:  # a plain step: the cached propagators of h
        tau = h
    end = _trial(run, tau, on)
    lift, touch = _switches(run, tau, end) if nc else (np.zeros(0, bool), np.zeros(0, bool))
    chatter = depth >= MAX_SWITCHES_PER_STEP or tau < 1e-9 * h
    if not (lift.any() or touch.any()) or chatter:
        _accept(run, tau, end, t1)
        if chatter:  # take the contact set of the step end as it is (counted)
            run.chattered += 1
            run.active[:nc] = presses(end.penetrations[0], end.forces[0, :nc])
        if chatter or (on and t1 >= exit_time):  # the cabin may have just left: inputs without it
            _restart(run, _levels(ops, run.compiled, t1, end.q, end.v, run.active))
        return
    times = [(_switch_time(run.forces[:, j], end.forces[:, j], tau), j) for j in np.flatnonzero(lift)]
    times += [(_switch_time(run.penetrations[:, j], end.penetrations[:, j], tau), j) for j in np.flatnonzero(touch)]
    s, j = min(times)
    s = min(max(s, 0.0), tau)
    if s > 1e-12 * h:
        _accept(run, s, _trial(run, s, on))
        run.substeps += 1
    run.active[j] = not run.active[j]
    _restart(run, _levels(ops, run.compiled, run.t, run.q, run.v, run.active))
    run.events += 1
    if run.t < t1:
        advance(run, t1, depth + 1)


def state_at(run: March, t: float) -> np.ndarray:
    """[q, v] (2 no) at a time t (s) inside the step just taken (exact at segment ends, dense inside)."""
    for seg in run.segments:
        if t <= seg.t0 + seg.tau * (1 + 1e-12):
            sigma = t - seg.t0
            if abs(sigma - seg.tau) <= 1e-12 * seg.tau:  # a segment end is the next one's start
                continue
            if abs(sigma) <= 1e-12 * seg.tau:
                return np.concatenate([seg.q, seg.v])
            C = run.tables.dense_output(sigma, seg.tau)
            qv = np.einsum("nkd,nd->kn", C, np.column_stack([seg.q, seg.v, seg.inputs_start, seg.inputs_end]))
            return qv.ravel()
    return np.concatenate([run.q, run.v])


#: Largest h * omega_c for the stiffest point coupling: at 1.3 the order-8 hold
#: still agrees with solve_ivp at rtol 1e-6 on the reference scenario, at 1.9 it
#: is twenty times worse (tests/galerkin/test_modal.py, the report's numbers).
STEP_TIMES_COUPLING_FREQUENCY = 1.3


def coupling_frequency(system: RopeSystem) -> float:
    """Frequency of the stiffest point spring between the rope and a body, rad/s.

    A point of N sine modes carries the rope mass mu L / N; a contact, the
    cabin suspension or the tail under a "mass" cabin, of stiffness k against
    it (and the sheave or cabin mass on its other side) oscillates at
    sqrt(k (N / (mu L) + 1 / m_other)). For the mass that is about the
    highest mode's frequency N pi c / L: a fixed step of 4 ms against it
    (h omega = 11 at 512 modes) made the mass load diverge.
    """
    modes, tw, cab = system.modes, system.tower, system.cabin
    inverse_point = float(np.sum(1.0 / modes.mass)) / 2.0  # sum sin^2 / M_n, sin^2 ~ 1/2 on average
    springs = []
    if tw.kind != "none":
        other = 1.0 / tw.sheave_mass if tw.kind == "sprung" else 0.0
        springs.append(tw.contact_stiffness * (inverse_point + other))
    if cab.load == "oscillator":
        springs.append(cab.stiffness * (inverse_point + 1.0 / cab.mass))
    if cab.load == "mass":  # held by the tail of the series, 1/R ~ pi^2 S N / L (galerkin.residual)
        springs.append(tail_stiffness(modes) * (inverse_point + 1.0 / cab.mass))
    return math.sqrt(max(springs)) if springs else 0.0


def tail_stiffness(modes) -> float:
    """1 / R(x, x) of the string modes beyond N away from the anchors, L / (pi^2 S N) inverted, N/m.

    The plain-series mass (no tail) sits rigidly on the series point instead;
    its force then carries the highest mode, of about the same frequency.
    """
    return math.pi**2 * modes.tension * len(modes.k) / modes.span


def step_length(settings: GalerkinSettings, dt_out: float, system: RopeSystem) -> float:
    """The fixed step: the largest whole multiple or fraction of the output step
    not above galerkin.step nor STEP_TIMES_COUPLING_FREQUENCY / omega_c."""
    omega = coupling_frequency(system)
    target = min(settings.step, STEP_TIMES_COUPLING_FREQUENCY / omega if omega > 0 else math.inf)
    if target >= dt_out:
        return dt_out * math.floor(target / dt_out + 1e-9)
    return dt_out / math.ceil(dt_out / target - 1e-9)


def special_steps(ops: Operators, t_end: float) -> np.ndarray:
    """Steps (index s over [s h, (s + 1) h]) that the compiled loop leaves to :func:`advance`.

    The cabin's exit inside or at the end of a step, a pass of the cabin over a
    fixed contact (a kink of R; the compiled loop finds a rocker's itself), and a
    last step shorter than h. Marking a step that needs none costs time only.
    """
    h, cab = ops.step, ops.system.cabin
    marks = ops.residual.passes.tolist() if ops.residual is not None and not ops.layout.rocker else []
    last = int(t_end / h)
    found = {s for s in range(max(0, last - 2), last + 3) if abs(min((s + 1) * h, t_end) - s * h - h) > 1e-9 * h}
    if ops.layout.cabin_present and math.isfinite(cab.exit_time):
        marks.append(cab.exit_time)
    for p in marks:
        for s in range(max(0, int(p / h) - 2), int(p / h) + 3):
            if s * h - 1e-6 * h < p < min((s + 1) * h, t_end) + 1e-6 * h:
                found.add(s)
    return np.array(sorted(found), dtype=np.int64)


def run_modal(
    system: RopeSystem,
    y0: np.ndarray,
    t_out: np.ndarray,
    settings: GalerkinSettings,
    progress: Callable[[float], None] | None,
    levels: int = LEVELS,
    kernel: str | None = None,
) -> tuple[np.ndarray, dict[str, Any]]:
    """March with the fixed step of :func:`step_length`; outputs inside a step by dense output.

    ``kernel`` (default galerkin.kernel of the settings): "numba" takes the runs of
    plain steps in the compiled loop (galerkin.kernel), "numpy" every step in
    :func:`galerkin.marcher.step` (the reference).
    """
    dt_out = float(t_out[1] - t_out[0]) if len(t_out) > 1 else float(t_out[0])
    h = step_length(settings, dt_out, system)
    phi0 = float(y0[system.n]) if system.tower.kind == "rocker" else 0.0
    ops = build_operators(system, h, levels, phi0)
    lay = ops.layout
    no, yc, spring = lay.oscillators, lay.cabin_index, lay.spring_cabin
    # The compiled loop knows the point laws of contacts, the oscillator spring and the tail mass's
    # law (R F = y_c - w_N), not the plain-series mass's inertia: that load takes the numpy steps.
    compiled_ok = (kernel or settings.kernel) == "numba" and not ops.layout.inertial_cabin
    tables = Tables(ops)
    compiled = _compiled_plan(ops, tables, t_out) if compiled_ok else None
    run = start_march(ops, y0[:no].copy(), y0[no:].copy(), tables, compiled)
    states = np.empty((len(t_out), 2 * no))
    states[0] = y0
    t_end, k, steps = float(t_out[-1]), 1, 0
    held = run.q[yc] if spring else 0.0
    deferred: dict[float, list[tuple]] = {}  # dense outputs inside plain steps, done in one batch
    while k < len(t_out):
        if compiled is not None:
            steps, k, held = _compiled_steps(compiled, run, steps, k, held, states)
            if progress is not None:
                progress(run.t)
            if k >= len(t_out):
                break
        run.segments = []
        advance(run, min((steps + 1) * h, t_end))
        steps += 1
        left = spring and not (run.t < system.cabin.exit_time)
        if left:  # the cabin has left: its coordinate stays put
            run.q[yc], run.v[yc], run.inputs[yc] = held, 0.0, 0.0
        else:
            held = run.q[yc] if spring else 0.0
        first = run.segments[0] if len(run.segments) == 1 and run.segments[0].tau == h else None  # a plain step
        while k < len(t_out) and t_out[k] <= run.t + 1e-9 * h:
            sigma = float(t_out[k]) - first.t0 if first is not None else 0.0
            if first is not None and sigma < h * (1 - 1e-9):
                deferred.setdefault(round(sigma, 12), []).append(
                    (k, first.q, first.v, first.inputs_start, first.inputs_end)
                )
            else:
                states[k] = state_at(run, float(t_out[k]))
            k += 1
        if progress is not None and steps % 200 == 0:
            progress(run.t)
    for sigma, items in deferred.items():
        index, q0, v0, U0, U1 = (np.array(part) for part in zip(*items))
        data = np.concatenate([q0[..., None], v0[..., None], U0, U1], axis=2)  # (outputs, no, 2L + 2)
        C = run.tables.dense_output(sigma, h)
        states[index] = np.einsum("nkd,snd->skn", C, data).reshape(len(items), 2 * no)
    if spring:  # after the exit the cabin coordinate is the frozen value
        after = t_out >= system.cabin.exit_time
        states[after, yc], states[after, no + yc] = held, 0.0
    return states, {
        "steps": steps,
        "step_s": h,
        "hold_levels": levels,
        "order": 2 * levels,
        "contact_events": run.events,
        "event_substeps": run.substeps,
        "unresolved_switch_steps": run.chattered,
        "kernel": (kernel or settings.kernel) if compiled_ok else "numpy",
    }


def _compiled_plan(ops: Operators, tables: Tables, t_out: np.ndarray):
    """The compiled loop's plan of a run (galerkin.kernel; imported here, so numpy runs load no Numba)."""
    from galerkin import kernel

    h = ops.step
    return kernel.plan(
        ops,
        tables.compiled_propagation(h),
        tables.dense_output,
        tables.sample_weights(h),
        t_out,
        special_steps(ops, float(t_out[-1])),
    )


def _compiled_steps(pl, run: March, steps: int, k: int, held: float, states: np.ndarray) -> tuple[int, int, float]:
    """Plain steps from ``steps`` up to the next special step or contact switch in the compiled loop.

    Returns the next step, the next output and the held cabin coordinate; the
    march state moves on (its arrays are replaced, never written: the numpy
    path's deferred outputs hold references to them).
    """
    from galerkin import kernel

    index = int(np.searchsorted(pl.special, steps))
    if index < len(pl.special) and pl.special[index] == steps:
        return steps, k, held
    last = int(pl.special[index]) if index < len(pl.special) else pl.steps
    q, v, U = run.q.copy(), run.v.copy(), np.ascontiguousarray(run.inputs.T)
    F, P = run.forces.copy(), run.penetrations.copy()
    h, exit_time = run.ops.step, run.ops.system.cabin.exit_time
    s, k, held, status = kernel.run_plain(pl, h, exit_time, steps, last, q, v, U, F, P, run.active, held, k, states)
    if status == 2:
        raise SolverError(f"modal integrator: singular or non-finite point-force system at t = {(s + 1) * h:.6g} s")
    if s > steps:
        run.t, run.q, run.v, run.inputs, run.forces, run.penetrations = s * h, q, v, U.T.copy(), F, P
    return s, k, held
