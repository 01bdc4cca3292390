r"""The cable-way cabin from hand-derived equations of motion (model family "ode").

Derivation (Newton-Euler equations projected with the global Jacobian, which
for this holonomic, scleronomic system is Lagrange's equations). Geometry and
signs are those of :mod:`cableway.params`:
e_t = (cos a, sin a), e_n = (sin a, -cos a), generalised coordinates
q = (s, u, beta).

Positions of the three centres of mass::

    r1 = s e_t
    r2 = s e_t + (r + u) e_n
    r3 = r2 + l c(beta),    c(beta) = (-sin beta, -cos beta)

c(beta) is the straight-down unit vector turned clockwise by beta, so
beta > 0 moves the cabin downhill (-x). The cabin's orientation is -beta
(counter-clockwise positive), the bearing and the trolley do not turn.

Jacobians dr_i/dq (columns for s, u, beta)::

    J1 = [e_t, 0, 0]
    J2 = [e_t, e_n, 0]
    J3 = [e_t, e_n, l p(beta)],  p = dc/dbeta = (-cos beta, sin beta)
    J_rot3 = [0, 0, -1]

With e_t.e_n = 0, e_t.p = -cos(a + beta), e_n.p = -sin(a + beta), the
symmetric mass matrix M = sum m_i J_i^T J_i + I3 J_rot3^T J_rot3 is::

    M = [[m1 + m2 + m3,  0,          -m3 l cos(a + beta)],
         [0,             m2 + m3,    -m3 l sin(a + beta)],
         [sym.,          sym.,        I3 + m3 l^2       ]]

The convective accelerations dJ_i/dt q-dot are zero for bodies 1 and 2 and
l beta-dot^2 (sin beta, cos beta) for the cabin; projected with J3^T they give
k = m3 l beta-dot^2 (sin(a + beta), -cos(a + beta), 0). Applied forces,
projected the same way (gravity (0, -m_i g) on every body, the towing rope on
the trolley, the bearing spring and damper along e_n, the rotational damper
on beta-dot)::

    Q_s    = -(m1 + m2 + m3) g sin a + cs (w0 R t - s)    (t > 0; -cs s before)
    Q_u    =  (m2 + m3) g cos a - cf u - d u-dot
    Q_beta = -m3 g l sin beta - Dbeta beta-dot

and the equations of motion are M(beta) q-ddot + k(beta, beta-dot) = Q.
The constraint forces (trolley on the rope, bearing in its guide, the hinge)
drop out because J^T is orthogonal to them.

Static equilibrium (drum at rest, q-dot = 0): Q = 0 gives
s0 = -(m1 + m2 + m3) g sin a / cs, u0 = (m2 + m3) g cos a / cf, beta0 = 0.
The seed's own start value u0 = m3 g cos(a) / cf omits the bearing's weight;
with it the bearing would not be at rest (checked by the tests).

Energy with the drum at rest: E = T + V with T = q-dot^T M q-dot / 2 and
V = g (m1 y1 + m2 y2 + m3 y3) + cf u^2 / 2 + cs s^2 / 2; dE/dt = -d u-dot^2
- Dbeta beta-dot^2, so E is conserved when both dampers are zero.
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

from cableway.params import Cableway
from cableway.result import CablewayResult
from ropeway_spec.errors import SolverError

#: Integrator name -> solve_ivp method (the one table of solvers).
METHODS = {"RK45": "RK45", "RK23": "RK23", "DOP853": "DOP853", "Radau": "Radau", "BDF": "BDF", "LSODA": "LSODA"}


class Parameters(NamedTuple):
    """Parameters in the units of the equations (rad, rad/s), for the hot loop."""

    m1: float
    m2: float
    m3: float
    I3: float
    g: float
    a: float
    v: float
    cf: float
    cs: float
    d: float
    Dbeta: float
    l: float
    r: float


def parameters(cw: Cableway) -> Parameters:
    return Parameters(
        cw.m1,
        cw.m2,
        cw.m3,
        cw.I3,
        cw.g,
        math.radians(cw.alpha),
        cw.drum_speed,
        cw.cf,
        cw.cs,
        cw.d,
        cw.Dbeta,
        cw.l,
        cw.r,
    )


def equilibrium(cw: Cableway) -> np.ndarray:
    """Static state [s0, u0, beta0, 0, 0, 0] (m, m, rad, m/s, m/s, rad/s), drum at rest."""
    a = math.radians(cw.alpha)
    u0 = (cw.m2 + cw.m3) * cw.g * math.cos(a) / cw.cf
    return np.array([cw.s0, u0, 0.0, 0.0, 0.0, 0.0])


def initial_state(cw: Cableway) -> np.ndarray:
    """The equilibrium displaced by the scenario's initial offsets, at rest."""
    return equilibrium(cw) + np.array([cw.s_offset, cw.u_offset, math.radians(cw.beta_offset), 0.0, 0.0, 0.0])


def _mass_entries(p: Parameters, beta: float) -> tuple[float, float, float, float, float]:
    """(M11, M22, M33, M13, M23) of the mass matrix M(beta); M12 = 0 (the arrowhead), SI."""
    c, s = math.cos(p.a + beta), math.sin(p.a + beta)
    return p.m1 + p.m2 + p.m3, p.m2 + p.m3, p.I3 + p.m3 * p.l**2, -p.m3 * p.l * c, -p.m3 * p.l * s


def mass_matrix(p: Parameters, beta: float) -> np.ndarray:
    """Symmetric mass matrix M(beta) of q = (s, u, beta), SI."""
    m11, m22, m33, m13, m23 = _mass_entries(p, beta)
    return np.array([[m11, 0.0, m13], [0.0, m22, m23], [m13, m23, m33]])


def generalized_forces(p: Parameters, t: float, y: np.ndarray) -> np.ndarray:
    """Q - k: applied forces minus convective terms, projected on (s, u, beta)."""
    s, u, beta, _, ud, bd = y
    drum = p.v * t if t > 0.0 else 0.0
    centrifugal = p.m3 * p.l * bd**2
    return np.array(
        [
            -(p.m1 + p.m2 + p.m3) * p.g * math.sin(p.a) + p.cs * (drum - s) - centrifugal * math.sin(p.a + beta),
            (p.m2 + p.m3) * p.g * math.cos(p.a) - p.cf * u - p.d * ud + centrifugal * math.cos(p.a + beta),
            -p.m3 * p.g * p.l * math.sin(beta) - p.Dbeta * bd,
        ]
    )


def rhs(t: float, y: np.ndarray, p: Parameters) -> np.ndarray:
    """First-order form y' = (q-dot, M^-1 (Q - k)).

    M couples s and u only through beta (an arrowhead matrix, ``mass_matrix``), so M^-1 f is the Schur
    complement's closed form in plain floats: np.linalg.solve of the 3x3 cost 25 of the 45 us an
    evaluation took, and a cable-way section makes 180 000 of them.
    """
    f1, f2, f3 = generalized_forces(p, t, y)
    m11, m22, m33, m13, m23 = _mass_entries(p, y[2])
    bdd = (f3 - m13 * f1 / m11 - m23 * f2 / m22) / (m33 - m13 * m13 / m11 - m23 * m23 / m22)
    return np.array([y[3], y[4], y[5], (f1 - m13 * bdd) / m11, (f2 - m23 * bdd) / m22, bdd])


def energy(cw: Cableway, y: np.ndarray) -> np.ndarray:
    """Total energy with the drum at rest, J, for states y of shape (6,) or (n, 6)."""
    p = parameters(cw)
    y = np.atleast_2d(y)
    s, u, beta = y[:, 0], y[:, 1], y[:, 2]
    kinetic = np.array([0.5 * qd @ mass_matrix(p, b) @ qd for b, qd in zip(beta, y[:, 3:])])
    height2 = s * math.sin(p.a) - (p.r + u) * math.cos(p.a)
    height3 = height2 - p.l * np.cos(beta)
    gravity = p.g * (p.m1 * s * math.sin(p.a) + p.m2 * height2 + p.m3 * height3)
    return kinetic + gravity + 0.5 * p.cf * u**2 + 0.5 * p.cs * s**2


def output_times(cw: Cableway) -> np.ndarray:
    """The output grid t_k = k output_step up to the duration, s."""
    count = int(np.floor(cw.duration / cw.output_step + 1e-9)) + 1
    return np.arange(count) * cw.output_step


def integrate(cw: Cableway) -> tuple[np.ndarray, np.ndarray, dict]:
    """Time, states (nt, 6) on the output grid and solver statistics.

    Raises :class:`SolverError` with solve_ivp's message on failure.
    """
    t = output_times(cw)
    sol = solve_ivp(
        rhs,
        (0.0, t[-1]),
        initial_state(cw),
        method=METHODS[cw.ode_solver],
        t_eval=t,
        args=(parameters(cw),),
        rtol=cw.rtol,
        atol=cw.atol,
    )
    if sol.status != 0 or sol.y.shape[1] != t.size:
        raise SolverError(f"solve_ivp ({cw.ode_solver}): {sol.message}")
    stats = {
        "solver": cw.ode_solver,
        "rtol": cw.rtol,
        "atol": cw.atol,
        "rhs_evaluations": int(sol.nfev),
        "jacobian_evaluations": int(sol.njev),
        "lu_decompositions": int(sol.nlu),
    }
    return t, sol.y.T, stats


def simulate(cw: Cableway) -> CablewayResult:
    """Run from the static equilibrium (plus offsets) and return the outputs on the grid."""
    start = time.perf_counter()
    t, y, stats = integrate(cw)
    wall = time.perf_counter() - start
    s_desired = cw.drum_speed * t + cw.s0
    return CablewayResult(
        model="ode",
        t=t,
        s=y[:, 0],
        u=y[:, 1],
        beta_deg=np.degrees(y[:, 2]),
        excursion=y[:, 0] - s_desired,
        energy=energy(cw, y),
        wall_time_s=wall,
        solver=stats,
    )
