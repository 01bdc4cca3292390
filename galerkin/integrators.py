"""The table of time integrators, looked up by the name in galerkin.solver.

Every entry has the signature ``run(system, y0, t_out, settings, progress)
-> (states at t_out, statistics)``. The run is split at the time each cabin
leaves the rope, where the right-hand side jumps, so that no method has to
step across the discontinuity.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from galerkin.block_bdf import SecondOrderBDF
from galerkin.modal import run_modal
from galerkin.settings import GalerkinSettings
from galerkin.system import RopeSystem
from ropeway_spec.errors import SolverError

#: Longest solve_ivp step in output steps. The run starts and ends in
#: equilibrium-like states (the cabin's modal load vanishes at x = 0 and x = L),
#: where an error estimate alone would let a step jump over the whole passage.
MAX_STEP_OUTPUTS = 10
#: Methods that get the analytic Jacobian (implicit ones).
IMPLICIT = ("Radau", "BDF", "LSODA")
#: solve_ivp's method for a name where it is not scipy's own: BDF factors its Newton
#: matrix by the blocks of y = (q, v) (galerkin.block_bdf; the same solution to rounding).
METHODS: dict[str, Any] = {"BDF": SecondOrderBDF}


def segments(system: RopeSystem, t_end: float) -> list[tuple[float, float, tuple[bool, ...]]]:
    """(t0, t1, which cabins are on the rope) pieces of [0, t_end], split where a cabin leaves."""
    exits = [c.exit_time if c.present else 0.0 for c in system.cabins]
    ends = [*sorted({e for e in exits if 0.0 < e < t_end}), t_end]
    starts = [0.0, *ends[:-1]]
    return [(t0, t1, tuple(t0 < e for e in exits)) for t0, t1 in zip(starts, ends)]


def run_scipy(
    method: str,
    system: RopeSystem,
    y0: np.ndarray,
    t_out: np.ndarray,
    settings: GalerkinSettings,
    progress: Callable[[float], None] | None,
) -> tuple[np.ndarray, dict[str, Any]]:
    """Integrate with scipy.integrate.solve_ivp(method), segment by segment."""
    states = np.empty((len(t_out), len(y0)))
    stats = {"nfev": 0, "njev": 0, "nlu": 0}
    y = np.asarray(y0, dtype=float)
    step = float(t_out[1] - t_out[0]) if len(t_out) > 1 else float(t_out[-1])
    for t0, t1, on_rope in segments(system, float(t_out[-1])):
        mask = (t_out >= t0) & ((t_out < t1) | (t1 == t_out[-1]))
        t_eval = np.unique(np.concatenate([t_out[mask], [t1]]))
        options = {"jac": system.jacobian(on_rope)} if method in IMPLICIT else {}
        sol = solve_ivp(
            _reporting(_rhs(system, on_rope, settings.kernel), progress),
            (t0, t1),
            y,
            method=METHODS.get(method, method),
            t_eval=t_eval,
            rtol=settings.rtol,
            atol=settings.atol,
            first_step=min(step, t1 - t0) / 10,
            max_step=MAX_STEP_OUTPUTS * step,
            **options,
        )
        if not sol.success:
            raise SolverError(
                f"solve_ivp({method}) failed at t = {sol.t[-1] if sol.t.size else t0:.6g} s: {sol.message}"
                + _stiff_end_hint(system, method, t1)
            )
        states[mask] = sol.y.T[np.isin(t_eval, t_out[mask])]
        y = sol.y[:, -1]
        for key in stats:
            stats[key] += int(getattr(sol, key))
    return states, stats


def _stiff_end_hint(system: RopeSystem, method: str, t1: float) -> str:
    """A hint when an explicit method fails in a segment ending where a tail mass reaches an anchor.

    Its law R F = y_c - w_N stiffens without bound as R -> 0 at the anchor.
    """
    tail = any(c.sprung and c.load == "mass" and abs(c.exit_time - t1) < 1e-9 for c in system.cabins)
    if not tail or method in IMPLICIT:
        return ""
    return " (a 'mass' cabin on the residual tail stiffens as it reaches the anchor: use an implicit galerkin.solver, e.g. LSODA)"


def _rhs(system: RopeSystem, on_rope: tuple[bool, ...], kernel: str) -> Callable:
    """The right-hand side of one segment: compiled (galerkin.rhs_kernel) where it carries the system."""
    if kernel == "numba":
        from galerkin import rhs_kernel  # imported here: numpy runs load no Numba

        if rhs_kernel.supported(system):
            return rhs_kernel.compiled_rhs(system, on_rope)
    return system.rhs(on_rope)


def _reporting(f: Callable, progress: Callable[[float], None] | None) -> Callable:
    """Wrap a right-hand side to report the time now and then (result unchanged)."""
    if progress is None:
        return f
    calls = [0]

    def wrapped(t: float, y: np.ndarray) -> np.ndarray:
        calls[0] += 1
        if calls[0] % 500 == 0:
            progress(t)
        return f(t, y)

    return wrapped


#: Integrator name -> run function (names as in ropeway_spec.scenario.GALERKIN_SOLVERS).
INTEGRATORS: dict[str, Callable[..., tuple[np.ndarray, dict[str, Any]]]] = {
    **{name: partial(run_scipy, name) for name in ("RK45", "DOP853", "Radau", "BDF", "LSODA")},
    "modal": run_modal,
}
