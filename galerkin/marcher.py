"""One step of the "modal" integrator (see galerkin.modal): its data and its algebra.

Data, built once per run by pure builders:

- :class:`Layout` (:func:`build_layout`): which oscillator index is a mode, a
  support coordinate or the cabin coordinate; how many point forces and
  derivative levels a step carries; where each sits in the stacked arrays.
- :class:`Operators` (:func:`build_operators`): the run's constants (the
  oscillator table, the law and observation matrices, the fixed input
  directions, the residual-flexibility constants in :class:`ResidualConstants`).
- :class:`Propagation` (:func:`build_propagation`): the exact propagators of
  one step length.

Functions: :func:`step` takes one step with the contact set held;
:func:`levels_at` gives the input and force derivative levels at a known
state (the start of the run and after a contact switch). The pieces of a step
(:func:`geometry`, :func:`directions`, :func:`known_inputs`, :func:`laws`,
:func:`residual_terms`) are functions of the operators and their arguments only.

Array conventions (oscillator-major): inputs U (no, L) = the generalized
force on each oscillator and its first L - 1 time derivatives; state levels Q
(no, L + 2) = the coordinate and its first L + 1 time derivatives; directions
D (no, L, r) = the inputs per unit point force level; the unknown force levels
X (L r) ordered level by level. Forces in N, coordinates in m (modes, sheave
heights, the cabin) or rad (the rocker), time derivatives per s^l.

The "mass" cabin on the residual tail (the default) is the oscillator
cabin with its spring replaced by the tail: its own y_c, the law 0 = (w_N -
y_c) + R-part (scale 1, no own force: ``own_identity``, :func:`_own`), and
no force at all while it sits on an anchor (R = 0). The plain-series
inertial "mass" cabin's load, m (g + d^2 w_p/dt^2) at the cabin point
x_p(t), is the last point force (index nc) of a coupled step: its law is the
``shift = 2`` row block of :func:`_law_matrix` (the weight m g in
``law_constant``), its direction is the cabin row in :func:`directions`; the
level-by-level solve of the inertia at a known state is :func:`_inertial_level`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.linalg.lapack import dgesv

from galerkin.contact import law_coefficients
from galerkin.holds import propagators
from galerkin.residual import compliance_levels, leibniz, string_stiffness
from galerkin.supports import above_chord
from galerkin.system import RopeSystem
from ropeway_spec.errors import SolverError


# -- data -----------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Layout:
    """Index bookkeeping of the modal integrator.

    Oscillators (index o): the N modes (0..N-1), the support coordinates
    (N..N+nt-1: sprung sheave heights, or the rocker angle at N), the
    oscillator cabin's y_c (last). Point forces (index j): the nc sheave
    contacts, then the cabin when its force is an unknown of the step.
    """

    modes: int
    """N, the sine modes (oscillators 0..N-1)."""
    oscillators: int
    """no = N + nz, every scalar oscillator of the run."""
    contacts: int
    """nc, the sheave contacts (point forces 0..nc-1)."""
    forces: int
    """r, the unknown point forces per level: the contacts, then the coupled cabin."""
    levels: int
    """L, the derivative levels of every input held at a step end (order 2 L)."""
    cabin_levels: int
    """Lc, the x-derivatives of w observed under the cabin (L + 2 for the inertial cabin)."""
    observations: int
    """Rows of the observation matrix: the contacts' penetrations, w's x-derivatives under the cabin, y_c."""
    shape_derivatives: int
    """x-derivatives of the mode shapes a step needs (0..count-1)."""
    cabin_index: int
    """Oscillator of the cabin coordinate y_c (meaningful for the oscillator load)."""
    contact_body: np.ndarray
    """(nc,) oscillator each contact rides on (a sprung sheave, the rocker angle; unused when fixed)."""
    tower: str
    """Support kind: "none", "fixed", "sprung" or "rocker"."""
    load: str
    """Cabin load: "none", "force", "mass" or "oscillator"."""
    cabin_present: bool
    """Whether the scenario has a cabin."""
    tail: bool = False
    """The "mass" cabin on the series' residual tail: its own y_c, law R F = y_c - w_N (galerkin.cabin)."""

    @property
    def rocker(self) -> bool:
        """The contacts move with the rocker angle."""
        return self.tower == "rocker"

    @property
    def spring_cabin(self) -> bool:
        """The cabin has its own coordinate y_c: on its suspension spring, or the tail mass."""
        return self.load == "oscillator" or self.tail

    @property
    def rigid_cabin(self) -> bool:
        """The tail mass: its law holds no force of its own (R F = y_c - w_N)."""
        return self.tail

    @property
    def inertial_cabin(self) -> bool:
        """The plain-series mass: its inertia m (g + w_p'') loads the rope."""
        return self.load == "mass" and not self.tail

    @property
    def coupled(self) -> bool:
        """The cabin's force is an unknown of the step (spring or inertia)."""
        return self.spring_cabin or self.inertial_cabin


@dataclass(frozen=True, eq=False)
class ResidualConstants:
    """Constants of the residual flexibility (galerkin.residual) at the point forces.

    Points: the contacts, then the cabin for the "force" (known weight),
    "oscillator" and tail "mass" (unknown) loads; the plain-series "mass"
    cabin has none. The residual part of the point deflections' levels is
    W X + wk, entering the laws with ``law_sign`` (-k_c at a contact, F = k_c
    (y - w); +k_s at the cabin, F_c = k_s (w - y_c); +1 for the tail mass,
    0 = w - y_c); ``force_sign`` turns X into upward forces.
    """

    cabin_point: bool
    """The cabin is a point force of R (force and oscillator loads)."""
    unknown_points: int
    """Points whose force is unknown (contacts, the spring cabin)."""
    force_sign: np.ndarray
    """(unknown_points,) +1 for a contact, -1 for the spring cabin."""
    law_sign: np.ndarray
    """(r,) dF/dw of each law, N/m."""
    law_sign_rows: np.ndarray
    """(L r,) law_sign for every level."""
    leibniz: np.ndarray
    """(L, L, L) binomials of the Leibniz rule (galerkin.residual.leibniz)."""
    inverse_string: np.ndarray
    """(N,) 1 / (S k_n^2 L / 2), m/N."""
    level_shift_T: np.ndarray
    """(L L, L): binom(l, m) where l - l2 = m, flattened for one product."""
    fixed_positions: np.ndarray
    """(L, nc) fixed contacts' x and its time derivatives, m, m/s, ..."""
    passes: np.ndarray
    """Sorted times the cabin passes a contact (kinks of R), s."""


@dataclass(frozen=True, eq=False)
class Operators:
    """Constants of one fixed-step run (see the module docstring for the array conventions)."""

    system: RopeSystem
    layout: Layout
    step: float
    """The fixed step h, s."""
    rest_angle: float
    """Static rocker angle phi_0, rad (the rocker's stiffness is linearised there)."""
    mass: np.ndarray
    """(no,) oscillator masses: modal, sheave (kg), rocker inertia (kg m^2), cabin."""
    damping: np.ndarray
    """(no,) oscillator damping, N s/m (N m s/rad)."""
    stiffness: np.ndarray
    """(no,) oscillator stiffness, N/m (N m/rad; the rocker's -m g d cos phi_0)."""
    weight_moment: float
    """m_tot g d of the rocker, N m."""
    shape_scale: np.ndarray
    """(count, N) +-k^a of the a-th x-derivative of sin(k x)."""
    shape_parity: np.ndarray
    """(count,) 0 where the a-th derivative is a sine, 1 a cosine."""
    gravity_input: np.ndarray
    """(no, L) the self-weight's modal load, N (level 0 only)."""
    contact_weight: np.ndarray
    """(nc,) d(penetration)/d(body coordinate) of the fixed and sprung contacts."""
    fixed_directions: np.ndarray
    """(no, L, r) directions that do not move: sheave springs, fixed contacts."""
    fixed_contact_shapes: np.ndarray | None
    """(count, nc, N) shape rows at fixed contacts (None on a rocker or without contacts)."""
    law_matrix: np.ndarray
    """(L r, observations (L + 2)) every force level as a combination of observed levels."""
    law_constant: np.ndarray
    """(L r,) constant terms of the laws (the inertial cabin's weight), N."""
    fixed_observation: np.ndarray
    """(observations, no) the observation rows that do not move."""
    hold_binomials: np.ndarray
    """(L L, L) U_l = sum_{i + m = l} binom(l, i) (D_i X_m)."""
    speed_powers: np.ndarray
    """(L,) v^i, (m/s)^i: time derivatives of a shape row along the moving cabin."""
    frame: list
    """Rocker contact points in its frame, [(x, y)], m."""
    identity: np.ndarray
    """(L r, L r) the identity of the step's force system."""
    own_identity: np.ndarray
    """(L r, L r) the same with the rigid cabin rows zeroed (used while the cabin is on the rope)."""
    residual: ResidualConstants | None
    """None for the plain series (or no point forces)."""


@dataclass(frozen=True, eq=False)
class Propagation:
    """Exact propagators of every oscillator over one step of length tau.

    Q[:, k](end) = sum_i full[:, k, i] * [q, v, U0_0.., U1_0..][:, i] for the
    derivative levels k = 0..L+1; ``predictor`` the same with U1 extrapolated
    from U0 (Taylor); ``gains[:, k L + m, i]`` weighs direction D_i in the gain
    of force level m.
    """

    tau: float
    """Step length, s."""
    full: np.ndarray
    """(no, L + 2, 2 L + 2)."""
    predictor: np.ndarray
    """(no, L + 2, L + 2)."""
    gains: np.ndarray
    """(no, (L + 2) L, L)."""


@dataclass(frozen=True, eq=False)
class Geometry:
    """Contact points, their motion and the mode-shape rows there; the cabin's, at one time."""

    t: float
    """Time, s."""
    on: bool
    """Whether the cabin loads the rope (a step ending at the exit time sees it on)."""
    contact_y: Any
    """(nc,) contact point heights, m."""
    observation: np.ndarray
    """(observations, no) observed levels ob = observation @ Q (the rocker's beta column still to add)."""
    cabin_rows: np.ndarray
    """(L, N) d^i/dx^i sin(k x_p), i < L, 1/m^i."""
    contact_shapes: Any = None
    """rocker: (count, nc, N) shape rows at the contacts."""
    frame_x: Any = None
    """rocker: contact x relative to the pivot, m."""
    frame_y: Any = None
    """rocker: contact y relative to the pivot, m."""
    frame_rates: Any = None
    """rocker: (x', x'', x''') of the contacts, m/s^l."""
    angle_levels: Any = None
    """rocker: the predicted angle and its first three time derivatives, rad/s^l."""


@dataclass(frozen=True, eq=False)
class StepEnd:
    """The state at the end of a step."""

    q: np.ndarray
    """(no,) coordinates."""
    v: np.ndarray
    """(no,) rates."""
    inputs: np.ndarray
    """(no, L) input levels U1."""
    forces: np.ndarray
    """(L, r) force levels (an inactive contact's would-be force at level 0), N/s^l."""
    penetrations: np.ndarray
    """(L, nc) penetration levels, m/s^l."""


# -- builders -------------------------------------------------------------------------------
def build_layout(system: RopeSystem, levels: int) -> Layout:
    """The index bookkeeping of a run with ``levels`` derivative levels (1..4)."""
    if not 1 <= levels <= 4:
        raise ValueError("levels must be 1..4")
    tw, cab, n = system.tower, system.cabin, system.n
    nc, load = tw.sheaves, cab.load
    coupled = load in ("oscillator", "mass")
    tail = cab.sprung and load == "mass"
    cabin_levels = levels + 2 if load == "mass" and not tail else levels
    contact_body = {"sprung": n + np.arange(nc), "rocker": np.full(nc, n)}.get(tw.kind, np.zeros(nc, int))
    return Layout(
        modes=n,
        oscillators=n + system.nz,
        contacts=nc,
        forces=nc + int(coupled),
        levels=levels,
        cabin_levels=cabin_levels,
        observations=nc + (cabin_levels if cab.present else 0) + int(cab.sprung),
        shape_derivatives=max(levels, 4 if tw.kind == "rocker" else 1, cabin_levels),
        cabin_index=n + tw.dofs,
        contact_body=contact_body,
        tower=tw.kind,
        load=load,
        cabin_present=cab.present,
        tail=tail,
    )


def build_operators(system: RopeSystem, h: float, levels: int, rest_angle: float) -> Operators:
    """The constants of a fixed-step run with step h (s) about the static rocker angle (rad)."""
    lay = build_layout(system, levels)
    modes, tw, cab = system.modes, system.tower, system.cabin
    L, n, nc, r = levels, lay.modes, lay.contacts, lay.forces
    weight_moment = tw.total_mass * system.gravity * tw.axle_height
    mass, damping, stiffness = _oscillators(system, lay, weight_moment, rest_angle)
    count = lay.shape_derivatives
    shape_scale = modes.k ** np.arange(count)[:, None] * np.array([1, 1, -1, -1] * 2)[:count, None]
    shape_parity = np.arange(count) % 2
    gravity_input = np.zeros((lay.oscillators, L))
    gravity_input[:n, 0] = modes.gravity_load
    contact_weight = np.ones(nc) if tw.kind == "sprung" else np.zeros(nc)
    fixed_directions = np.zeros((lay.oscillators, L, r))
    if tw.kind == "sprung":
        fixed_directions[lay.contact_body, 0, np.arange(nc)] = -1.0
    law_matrix, law_constant = _law_matrix(system, lay)
    observation = np.zeros((lay.observations, lay.oscillators))
    if lay.spring_cabin:
        observation[-1, lay.cabin_index] = 1.0
    if nc:
        observation[np.arange(nc), lay.contact_body] = contact_weight
    fixed_shapes = None
    if nc and not lay.rocker:
        fixed_shapes = _shape_rows(modes.k, shape_scale, shape_parity, tw.sheave_x)
        fixed_directions[:n, 0, :nc] = fixed_shapes[0].T
        observation[:nc, :n] = -fixed_shapes[0]
    hold_binomials = np.zeros((L * L, L))
    for lv in range(L):
        for i in range(lv + 1):
            hold_binomials[i * L + lv - i, lv] = math.comb(lv, i)
    frame = tw.frame_points.tolist() if lay.rocker else []
    return Operators(
        system=system,
        layout=lay,
        step=h,
        rest_angle=rest_angle,
        mass=mass,
        damping=damping,
        stiffness=stiffness,
        weight_moment=weight_moment,
        shape_scale=shape_scale,
        shape_parity=shape_parity,
        gravity_input=gravity_input,
        contact_weight=contact_weight,
        fixed_directions=fixed_directions,
        fixed_contact_shapes=fixed_shapes,
        law_matrix=law_matrix,
        law_constant=law_constant,
        fixed_observation=observation,
        hold_binomials=hold_binomials,
        speed_powers=cab.speed ** np.arange(L),
        frame=frame,
        identity=np.eye(L * r),
        own_identity=np.diag(_own(lay, True, L)),
        residual=_residual_constants(system, lay, frame, rest_angle),
    )


def _own(lay: Layout, on: bool, levels: int = 1) -> np.ndarray:
    """(levels r,) each force's coefficient in its own law: 1, 0 for the rigid cabin on the rope."""
    own = np.ones(levels * lay.forces)
    if lay.rigid_cabin and on:
        own[lay.contacts :: lay.forces] = 0.0
    return own


def _oscillators(
    system: RopeSystem, lay: Layout, weight_moment: float, rest_angle: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mass, damping, stiffness) of every oscillator, in layout order."""
    modes, tw, cab = system.modes, system.tower, system.cabin
    mass: list[Any] = [modes.mass]
    damp: list[Any] = [modes.damping]
    stiff: list[Any] = [modes.stiffness]
    if tw.kind == "sprung":
        mass.append(np.full(tw.dofs, tw.sheave_mass))
        damp.append(np.zeros(tw.dofs))
        stiff.append(np.full(tw.dofs, tw.spring_stiffness))
    elif tw.kind == "rocker":
        mass.append([tw.inertia])
        damp.append([tw.pivot_damping])
        stiff.append([-weight_moment * math.cos(rest_angle)])
    if lay.spring_cabin:
        mass.append([cab.mass])
        damp.append([0.0])
        stiff.append([0.0])
    m, c, k = (np.concatenate([np.asarray(a, float) for a in arr]) for arr in (mass, damp, stiff))
    return m, c, k


def _law_matrix(system: RopeSystem, lay: Layout) -> tuple[np.ndarray, np.ndarray]:
    """(A (L r, observations (L + 2)), alpha (L r)): every force level as A @ observed levels + alpha.

    Contact rows: the contact law differentiated level by level (galerkin.contact).
    The cabin laws use d^j/dt^j w(x_p(t), t) = sum_i binom(j, i) v^i (d^i/dx^i w)^(j - i)
    with j = l (spring, k_s (w - y_c)) or l + 2 (inertia, m (g + w''): the mass-load rows).
    """
    L, r, nc, cab, tw = lay.levels, lay.forces, lay.contacts, system.cabin, system.tower
    width = L + 2
    A = np.zeros((L * r, lay.observations * width))
    alpha = np.zeros(L * r)
    per_penetration, per_rate = law_coefficients(tw.contact_stiffness, tw.contact_damping)
    for lv in range(L):
        for j in range(nc):
            A[lv * r + j, j * width + lv] = per_penetration
            A[lv * r + j, j * width + lv + 1] = per_rate
        if lay.coupled:
            shift, scale = (2, cab.mass) if lay.inertial_cabin else (0, 1.0 if lay.rigid_cabin else cab.stiffness)
            jj = lv + shift
            for i in range(jj + 1):
                A[lv * r + nc, (nc + i) * width + jj - i] = scale * math.comb(jj, i) * cab.speed**i
            if lay.spring_cabin:
                A[lv * r + nc, (lay.observations - 1) * width + lv] = -scale
    if lay.inertial_cabin:
        alpha[nc] = cab.weight
    return A, alpha


def _residual_constants(system: RopeSystem, lay: Layout, frame: list, rest_angle: float) -> ResidualConstants | None:
    """The constants of :class:`ResidualConstants`, or None without residual flexibility."""
    L, nc, r, cab = lay.levels, lay.contacts, lay.forces, system.cabin
    cabin_point = cab.point
    if not (system.residual and (nc + int(cabin_point)) > 0):
        return None
    law_sign = np.zeros(r)
    law_sign[:nc] = -system.tower.contact_stiffness
    if lay.spring_cabin:
        law_sign[nc] = 1.0 if lay.rigid_cabin else cab.stiffness
    level_shift = np.zeros((L, L, L))  # [m, l, l2] = binom(l, m) where l - l2 = m
    for m in range(L):
        for lv in range(m, L):
            level_shift[m, lv, lv - m] = math.comb(lv, m)
    fixed_positions = np.zeros((L, nc))
    if nc and not lay.rocker:
        fixed_positions[0] = system.tower.sheave_x
    passes = np.zeros(0)
    if cabin_point and cab.speed > 0:  # R(x_p, x_j) has a kink when the cabin passes contact j
        x = system.tower.sheave_x
        if lay.rocker:  # the contacts at the static angle (refined in pass_time)
            x = np.array([rocker_x(system, rest_angle, fx, fy) for fx, fy in frame])
        t = (x - cab.start) / cab.speed
        passes = np.sort(t[(t > 0) & (t < cab.exit_time)])
    return ResidualConstants(
        cabin_point=cabin_point,
        unknown_points=nc + int(lay.spring_cabin),
        force_sign=np.array([1.0] * nc + [-1.0] * int(lay.spring_cabin)),
        law_sign=law_sign,
        law_sign_rows=np.tile(law_sign, L),
        leibniz=leibniz(L),
        inverse_string=1.0 / string_stiffness(system.modes),
        level_shift_T=level_shift.reshape(L, L * L).T.copy(),
        fixed_positions=fixed_positions,
        passes=passes,
    )


def build_propagation(ops: Operators, tau: float) -> Propagation:
    """The exact propagators of a step of length tau, s (see :class:`Propagation`)."""
    L, no = ops.layout.levels, ops.layout.oscillators
    E, Cq, Cv = propagators(ops.mass, ops.damping, ops.stiffness, tau, L)
    Pi = np.zeros((L + 2, 2 * L + 2, no))
    Pi[0, 0], Pi[0, 1], Pi[0, 2:] = E[0], E[1], Cq
    Pi[1, 0], Pi[1, 1], Pi[1, 2:] = E[2], E[3], Cv
    for k in range(L):  # higher levels from the oscillator equation
        Pi[k + 2] = (-ops.damping * Pi[k + 1] - ops.stiffness * Pi[k]) / ops.mass
        Pi[k + 2, 2 + L + k] += 1.0 / ops.mass
    taylor = np.array(
        [[tau ** (d - lv) / math.factorial(d - lv) if d >= lv else 0.0 for d in range(L)] for lv in range(L)]
    )
    predictor = Pi[:, : L + 2].copy()
    predictor[:, 2:] += np.einsum("kln,ld->kdn", Pi[:, 2 + L :], taylor)
    H = np.zeros((L + 2, L, L, no))
    for m in range(L):
        for i in range(L - m):
            H[:, m, i] = Pi[:, 2 + L + m + i] * math.comb(m + i, i)
    return Propagation(
        tau=tau,
        full=np.ascontiguousarray(Pi.transpose(2, 0, 1)),
        predictor=np.ascontiguousarray(predictor.transpose(2, 0, 1)),
        gains=np.ascontiguousarray(H.transpose(3, 0, 1, 2).reshape(no, (L + 2) * L, L)),
    )


def dense_propagation(ops: Operators, sigma: float, tau: float) -> np.ndarray:
    """C (no, 2, 2L + 2): [q, v](sigma) = C @ [q0, v0, U0, U1] inside a step of length tau, s."""
    E, Cq, Cv = propagators(ops.mass, ops.damping, ops.stiffness, sigma, ops.layout.levels, span=tau)
    blocks = np.concatenate([np.array([[E[0], E[1]], [E[2], E[3]]]), np.array([Cq, Cv])], axis=1)
    return blocks.transpose(2, 0, 1).copy()


# -- geometry, directions, known inputs -----------------------------------------------------
def _shape_rows(k: np.ndarray, scale: np.ndarray, parity: np.ndarray, x: np.ndarray) -> np.ndarray:
    """d^a/dx^a sin(k x) for a < len(parity), shape (count, len(x), N), 1/m^a."""
    sin_cos = np.sin(np.multiply.outer(x, k) + np.array([0.0, np.pi / 2])[:, None, None])  # sin and cos at once
    return sin_cos[parity] * scale[:, None, :]


def shape_rows(ops: Operators, x: np.ndarray) -> np.ndarray:
    """d^a/dx^a sin(k x) at points x (m) for every derivative a step needs, (count, len(x), N)."""
    return _shape_rows(ops.system.modes.k, ops.shape_scale, ops.shape_parity, x)


def rocker_x(system: RopeSystem, phi: float, fx: float, fy: float) -> float:
    """World x of a rocker frame point (fx, fy) at angle phi (rad), m."""
    return system.tower.pivot[0] + math.cos(phi) * fx - math.sin(phi) * fy


def cabin_x(ops: Operators, t: float) -> float:
    """The cabin position x_p(t), m (L once it has left)."""
    cab = ops.system.cabin
    return min(cab.start + cab.speed * t, cab.span)


def geometry(ops: Operators, t: float, pred: Any, on: bool) -> Geometry:
    """Contact points, their motion and the shape rows there, the cabin's, at time t (s).

    ``pred`` (no, >= 1): predicted state levels (the rocker's geometry needs its
    angle and rates); ``on``: whether the cabin loads the rope.
    """
    lay, tw = ops.layout, ops.system.tower
    nc, n = lay.contacts, lay.modes
    O = ops.fixed_observation.copy()
    xp = [cabin_x(ops, t)] if lay.cabin_present else []
    if not lay.rocker:
        if xp:
            O[nc : nc + lay.cabin_levels, :n] = shape_rows(ops, np.array(xp))[: lay.cabin_levels, 0]
        return Geometry(
            t=t,
            on=on,
            contact_y=above_chord(tw, tw.sheave_x, tw.sheave_top),
            observation=O,
            cabin_rows=O[nc : nc + lay.levels, :n],
            contact_shapes=ops.fixed_contact_shapes if nc else None,
        )
    ph = [0.0] * 4
    ph[: min(4, pred.shape[1])] = pred[n, :4].tolist()
    c, s = math.cos(ph[0]), math.sin(ph[0])
    xi = [c * fx - s * fy for fx, fy in ops.frame]
    eta = [s * fx + c * fy for fx, fy in ops.frame]
    p1, p2, p3 = ph[1], ph[2], ph[3]
    x1 = [-e * p1 for e in eta]
    x2 = [-e * p2 - x * p1 * p1 for x, e in zip(xi, eta)]
    x3 = [-e * p3 - 3 * x * p1 * p2 + e * p1**3 for x, e in zip(xi, eta)]
    S = shape_rows(ops, np.array([tw.pivot[0] + x for x in xi] + xp))
    O[:nc, :n] = -S[0, :nc]
    if xp:
        O[nc : nc + lay.cabin_levels, :n] = S[: lay.cabin_levels, nc]
    return Geometry(
        t=t,
        on=on,
        contact_y=[tw.pivot[1] + e - tw.chord_slope * (tw.pivot[0] + x) for x, e in zip(xi, eta)],
        observation=O,
        cabin_rows=O[nc : nc + lay.levels, :n],
        contact_shapes=S[:, :nc],
        frame_x=xi,
        frame_y=eta,
        frame_rates=(x1, x2, x3),
        angle_levels=ph,
    )


def directions(ops: Operators, geo: Geometry) -> np.ndarray:
    """d^i/dt^i of the input per unit force, shape (no, L, r)."""
    lay = ops.layout
    n, nc, L = lay.modes, lay.contacts, lay.levels
    D = ops.fixed_directions.copy()
    if lay.rocker:
        S, (x1, x2, x3) = geo.contact_shapes, geo.frame_rates
        # d^l/dt^l sin(k x(t)) = sum_a C[l, a] d^a/dx^a sin(k x), a = 1..3 (chain rule)
        C = np.array(
            [
                [(a, 0.0, 0.0) for a in x1],
                [(b, a * a, 0.0) for a, b in zip(x1, x2)],
                [(c, 3 * a * b, a**3) for a, b, c in zip(x1, x2, x3)],
            ]
        )  # [l, j, a]
        D[:n, 0, :nc] = S[0].T
        if L > 1:
            D[:n, 1:L, :nc] = np.einsum("lja,ajn->nlj", C[: L - 1], S[1:4])
        D[n, :, :nc] = -np.array([geo.frame_x, x1, x2, x3][:L])
    if lay.coupled and geo.on:  # the cabin's force (spring or the mass load) acts at x_p(t)
        D[:n, :, nc] = -(geo.cabin_rows * ops.speed_powers[:, None]).T
        if lay.spring_cabin:
            D[lay.cabin_index, 0, nc] = 1.0
    return D


def known_inputs(ops: Operators, geo: Geometry) -> np.ndarray:
    """Inputs that hold no unknown force, and their derivatives, shape (no, L), N/s^l."""
    lay, cab = ops.layout, ops.system.cabin
    n, L = lay.modes, lay.levels
    K = ops.gravity_input.copy()
    if lay.load == "force" and geo.on:
        K[:n] -= cab.weight * (geo.cabin_rows * ops.speed_powers[:, None]).T
    if lay.spring_cabin and geo.on:
        K[lay.cabin_index, 0] = -cab.weight
    if lay.rocker:  # weight moment beyond its linearisation at phi0
        p0, p1, p2, p3 = geo.angle_levels
        s, c, c0, mgd = math.sin(p0), math.cos(p0), math.cos(ops.rest_angle), ops.weight_moment
        rest = [
            mgd * (s - p0 * c0),
            mgd * (c - c0) * p1,
            mgd * ((c - c0) * p2 - s * p1**2),
            mgd * ((c - c0) * p3 - 3 * s * p1 * p2 - c * p1**3),
        ]
        K[n] += rest[:L]
    return K


# -- force laws ------------------------------------------------------------------------------
def _rocker_penetration(ops: Operators, geo: Geometry, pred: Any) -> tuple[np.ndarray, np.ndarray]:
    """(rest (nc, 4), beta (nc,)) of a rocker's penetration levels p^(l) = rest_l - R Q_l[:n] + beta phi^(l).

    rest: the predicted p*^(l) minus its part linear in T^(l) and phi^(l).
    """
    n, nc = ops.layout.modes, ops.layout.contacts
    S, ph = geo.contact_shapes, geo.angle_levels
    T = np.zeros((n, 4))
    T[:, : min(4, pred.shape[1])] = pred[:n, :4]
    Wall = (S[:4].reshape(4 * nc, n) @ T).reshape(4, nc, 4).tolist()  # [a][j][b]
    p0, p1, p2, p3 = ph
    beta, rest = [], []
    chord = ops.system.tower.chord_slope
    for j in range(nc):  # plain floats; the terms of w^(l) beyond W[0][l] = R . T^(l)
        W0, W1, W2, W3 = (Wall[a][j] for a in range(4))  # W_a[b] = d^a/dx^a d^b/dt^b w
        W1 = [W1[0] + chord, *W1[1:]]  # the rope's slope at rest includes the chord's (galerkin.supports)
        xi, eta, y = geo.frame_x[j], geo.frame_y[j], geo.contact_y[j]
        x1, x2, x3 = (geo.frame_rates[a][j] for a in range(3))
        b = xi + eta * W1[0]
        beta.append(b)
        rest.append(
            [
                y - b * p0,  # p = y - w, linear part -W0[0] + b phi
                0.0,  # level 1 has no rest: x1 = -eta phi', y1 = xi phi'
                (xi * p2 - eta * p1 * p1) - (2 * W1[1] * x1 + W2[0] * x1 * x1 + W1[0] * x2) - b * p2,
                (
                    (xi * p3 - 3 * eta * p1 * p2 - xi * p1**3)
                    - (
                        3 * W1[2] * x1
                        + 3 * W2[1] * x1 * x1
                        + W3[0] * x1**3
                        + 3 * W1[1] * x2
                        + 3 * W2[0] * x1 * x2
                        + W1[0] * x3
                    )
                    - b * p3
                ),
            ]
        )
    return np.array(rest), np.array(beta)


def observation(ops: Operators, geo: Geometry, pred: Any) -> tuple[np.ndarray, np.ndarray]:
    """(O, alpha): observed levels ob = O @ Q; penetration p^(l) = alpha_l + ob[j, l], shape (nc, L + 2)."""
    lay = ops.layout
    nc, L, O = lay.contacts, lay.levels, geo.observation
    alpha = np.zeros((nc, L + 2))
    if not nc:
        return O, alpha
    if not lay.rocker:
        alpha[:, 0] = geo.contact_y
        return O, alpha
    rest, beta = _rocker_penetration(ops, geo, pred)
    alpha[:, : min(4, L + 2)] = rest[:, : min(4, L + 2)]
    O = O.copy()
    O[np.arange(nc), lay.contact_body] = beta
    return O, alpha


def laws(ops: Operators, geo: Geometry, pred: Any, base: np.ndarray, gain: np.ndarray | None = None):
    """Force laws at the step end, X = law0 + Lam X on the active rows.

    ``base`` (no, L + 2) and ``gain`` (no, L + 2, L r): the end state levels
    Q = base + gain X. Returns law0 (L r), Lam (L r, L r) or None, and the
    penetration levels pen_base (nc, L + 2), pen_gain (nc, L + 2, L r) or None.
    """
    lay = ops.layout
    L, nc = lay.levels, lay.contacts
    O, alpha = observation(ops, geo, pred)
    ob = O @ base
    ob[:nc] += alpha
    law0 = ops.law_matrix @ ob.ravel() + ops.law_constant
    if gain is None:
        return law0, None, ob[:nc], None
    width = L * lay.forces  # explicit: no point forces gives empty arrays, not a -1 to infer
    og = (O @ gain.reshape(lay.oscillators, (L + 2) * width)).reshape(lay.observations * (L + 2), width)
    Lam = ops.law_matrix @ og
    return law0, Lam, ob[:nc], og.reshape(lay.observations, L + 2, width)[:nc]


def residual_terms(ops: Operators, geo: Geometry, D: np.ndarray, side: float):
    """(W (L r, L r), wk (L r), Rx (L, r, r), wk (L, r)) or None: the residual part of the
    point deflections' levels, W X + wk (see :class:`ResidualConstants`); ``side``: the
    limit taken where the cabin passes a contact (-1 at a step end, +1 at a start)."""
    res, lay, cab = ops.residual, ops.layout, ops.system.cabin
    if res is None:
        return None
    L, n, nc, r = lay.levels, lay.modes, lay.contacts, lay.forces
    positions = res.fixed_positions
    if lay.rocker:
        x0 = [ops.system.tower.pivot[0] + xi for xi in geo.frame_x]
        positions = np.array([x0, *geo.frame_rates])[:L]
    rows = D[:n, :, :nc].transpose(1, 2, 0)
    if res.cabin_point:
        cabin_positions = np.zeros((L, 1))
        cabin_positions[0, 0] = cabin_x(ops, geo.t)
        cabin_positions[1:2] = cab.speed
        positions = np.concatenate([positions, cabin_positions], axis=1)
        rows = np.concatenate([rows, (geo.cabin_rows * ops.speed_powers[:, None])[:, None, :]], axis=1)
    Rm = compliance_levels(positions, rows, ops.system.modes, res.leibniz, side, rows * res.inverse_string)
    k = res.unknown_points
    Rx = np.zeros((L, r, r))
    Rx[:, :k, :k] = Rm[:, :k, :k] * res.force_sign
    wk = np.zeros((L, r))
    if res.cabin_point and not lay.spring_cabin and geo.on:  # the weight of a "force" cabin, -m g up
        wk[:, :nc] = -cab.weight * Rm[:, :nc, nc]
    W = (res.level_shift_T @ Rx.reshape(L, r * r)).reshape(L, L, r, r).transpose(0, 2, 1, 3).reshape(L * r, L * r)
    return W, wk.ravel(), Rx, wk


def pass_time(ops: Operators, t0: float, t1: float, q: np.ndarray, v: np.ndarray) -> float | None:
    """First time in (t0, t1), s, where the cabin passes a contact (a kink of R), or None.

    A rocker contact moves with the angle: its pass is the fixed point of
    t = (x_j(phi(t)) - x_start) / v_cabin with phi(t) = phi + phi' (t - t0).
    """
    if ops.residual is None or not ops.residual.passes.size:
        return None
    cab, tol, h, n = ops.system.cabin, 1e-12 * ops.step, ops.step, ops.layout.modes
    times = ops.residual.passes
    if ops.layout.rocker:
        near = [t for t in times if t0 - 10 * h < t < t1 + 10 * h]
        if not near:
            return None
        moving = []
        for fx, fy in ops.frame:
            t = t0
            for _ in range(4):
                t = (rocker_x(ops.system, q[n] + v[n] * (t - t0), fx, fy) - cab.start) / cab.speed
            moving.append(t)
        times = np.array(moving)
    inside = times[(times > t0 + tol) & (times < t1 - tol)]
    return float(inside.min()) if inside.size else None


# -- the step --------------------------------------------------------------------------------------
def active_rows(ops: Operators, active: np.ndarray, on: bool) -> tuple[np.ndarray, np.ndarray]:
    """Row mask (L r) and 2-D mask (L r, L r) of the active force levels."""
    lay = ops.layout
    rows = np.tile(active, lay.levels).astype(float)
    if lay.coupled:
        rows[lay.contacts :: lay.forces] = float(on)
    return rows, np.outer(rows, rows)


def step(
    ops: Operators,
    prop: Propagation,
    t0: float,
    q: np.ndarray,
    v: np.ndarray,
    U0: np.ndarray,
    active: np.ndarray,
    on: bool,
    masks: tuple[np.ndarray, np.ndarray] | None = None,
) -> StepEnd:
    """One step from t0 (s) of length prop.tau with the contact set held.

    q, v (no,) the start state, U0 (no, L) its input levels, ``active`` (r,)
    the laws in force, ``on`` the cabin on the rope at the step end; ``masks``:
    :func:`active_rows` of (active, on) if the caller keeps them.
    """
    lay = ops.layout
    L, r, nc, no, tau = lay.levels, lay.forces, lay.contacts, lay.oscillators, prop.tau
    start = np.empty((no, 2 * L + 2))
    start[:, 0], start[:, 1], start[:, 2 : 2 + L] = q, v, U0
    pred = np.einsum("nki,ni->nk", prop.predictor, start[:, : L + 2]) if lay.rocker else None
    geo = geometry(ops, t0 + tau, pred, on)
    D, K = directions(ops, geo), known_inputs(ops, geo)
    start[:, 2 + L :] = K
    base = np.einsum("nki,ni->nk", prop.full, start)
    gain = np.matmul(prop.gains, D).reshape(no, L + 2, L * r)
    law0, Lam, pen_base, pen_gain = laws(ops, geo, pred, base, gain)
    res, rc = residual_terms(ops, geo, D, -1.0), ops.residual
    if res is not None and rc is not None:  # the laws see the corrected point deflections
        Lam = Lam + rc.law_sign_rows[:, None] * res[0]
        law0 = law0 + rc.law_sign_rows * res[1]
    if L * r:
        rows_on, keep = masks if masks is not None else active_rows(ops, active, on)
        identity = ops.own_identity if on else ops.identity
        *_, X, info = dgesv(identity - Lam * keep, law0 * rows_on)  # LAPACK directly: a tiny system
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
    U1 = K + (D.reshape(no * L, r) @ X.reshape(L, r).T).reshape(no, L * L) @ ops.hold_binomials
    Q1 = base + (gain.reshape(no * (L + 2), L * r) @ X).reshape(no, L + 2)
    return StepEnd(q=Q1[:, 0], v=Q1[:, 1], inputs=U1, forces=F, penetrations=P)


# -- levels at a known state ----------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Levels:
    """Input and force derivative levels at a known state."""

    inputs: np.ndarray
    """(no, L) input levels U."""
    active: np.ndarray
    """(r,) the laws in force."""
    forces: np.ndarray
    """(L, r) force levels F, N/s^l."""
    penetrations: np.ndarray
    """(L, nc) penetration levels, m/s^l."""


def _oscillator_acceleration(ops: Operators, U: np.ndarray, Q: np.ndarray, lv: int) -> np.ndarray:
    """Level lv + 2 of every coordinate from the oscillator equations, per s^(lv+2)."""
    return (U[:, lv] - ops.damping * Q[:, lv + 1] - ops.stiffness * Q[:, lv]) / ops.mass


def _inertial_level(ops: Operators, geo: Geometry, D: np.ndarray, Q: np.ndarray, F: np.ndarray, lv: int) -> float:
    """Level lv of the mass load m (g + w_p'') at a known state, N/s^lv.

    The inertia sees its own force through the acceleration: F = a + b F with
    a the law with F = 0 in the acceleration, b = m phi_p^T (D_0 / M) (Q is
    updated in place with the other forces' part of the acceleration).
    """
    lay, nc, n = ops.layout, ops.layout.contacts, ops.layout.modes
    F[lv, nc] = 0.0
    Q[:, lv + 2] += (D[:, 0] @ F[lv]) / ops.mass
    a = laws(ops, geo, Q, Q)[0].reshape(lay.levels, lay.forces)[lv, nc]
    b = ops.system.cabin.mass * float(geo.cabin_rows[0] @ (D[:n, 0, nc] / ops.mass[:n]))
    return a / (1.0 - b)


def levels_at(ops: Operators, t: float, q: np.ndarray, v: np.ndarray, active: np.ndarray | None = None) -> Levels:
    """Input, force and penetration levels at a known state (t s, q, v (no,)).

    Level l of the force laws needs the state derivatives up to l + 1, which need
    the input derivatives up to l - 1, so the levels follow one another. A second
    pass repeats it with the rocker geometry at the derivatives of the first.
    Without ``active`` the touching contacts (penetration > 0) are active.
    """
    lay = ops.layout
    L, r, no, nc = lay.levels, lay.forces, lay.oscillators, lay.contacts
    Q = np.zeros((no, L + 2))
    Q[:, 0], Q[:, 1] = q, v
    given = active is not None
    active = np.ones(r, bool) if active is None else active.copy()
    on = lay.cabin_present and t < ops.system.cabin.exit_time
    for _ in range(2):
        geo = geometry(ops, t, Q, on)
        D, K = directions(ops, geo), known_inputs(ops, geo)
        res = residual_terms(ops, geo, D, 1.0)
        if not given and nc:
            _, _, pen, _ = laws(ops, geo, Q, Q)
            active[:nc] = pen[:, 0] > 0
        if lay.coupled:  # a tail mass on an anchor loads the anchor, not the rope (R = 0 there)
            active[nc] = on and not (lay.rigid_cabin and ops.system.on_anchor(cabin_x(ops, t)))
        own = _own(lay, bool(active[nc])) if lay.coupled else np.ones(r)
        F, U = np.zeros((L, r)), np.zeros((no, L))
        for lv in range(L):
            U[:, lv] = K[:, lv] + sum(math.comb(lv, i) * D[:, i] @ F[lv - i] for i in range(1, lv + 1))
            Q[:, lv + 2] = _oscillator_acceleration(ops, U, Q, lv)
            law0, _, pen, _ = laws(ops, geo, Q, Q)
            F[lv] = np.where(active, law0.reshape(L, r)[lv], 0.0)
            if res is not None and ops.residual is not None:  # corrected deflections: a small system per level
                _, _, Rx, wk = res
                lower = wk[lv] + sum(math.comb(lv, m) * Rx[m] @ F[lv - m] for m in range(1, lv + 1))
                on_sign = ops.residual.law_sign * active
                F[lv] = np.linalg.solve(np.diag(own) - on_sign[:, None] * Rx[0], F[lv] + on_sign * lower)
            if lay.inertial_cabin and on:
                F[lv, nc] = _inertial_level(ops, geo, D, Q, F, lv)
            U[:, lv] += D[:, 0] @ F[lv]
            Q[:, lv + 2] = _oscillator_acceleration(ops, U, Q, lv)
    _, _, pen, _ = laws(ops, geo, Q, Q)
    P = pen[:, :L].T if nc else np.zeros((L, 0))
    if nc and res is not None:
        P = P - (res[0] @ F.ravel() + res[1]).reshape(L, r)[:, :nc]
    return Levels(inputs=U, active=active, forces=F, penetrations=P)
