"""Exudyn solver settings and calls: the integrator table, static and dynamic runs.

Exudyn prints to the C-level stdout; each call's output is captured so a
failure can quote Exudyn's own words, and is then passed on to stdout
unchanged (the command line files it into solver.log unless --verbose).
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Callable
from typing import Any

import exudyn as exu

from mbs_ropeway.settings import MbsSettings
from ropeway_spec.console import captured_stdout
from ropeway_spec.errors import SolverError


def _generalized_alpha(ss, settings: MbsSettings) -> None:
    ss.timeIntegration.generalizedAlpha.spectralRadius = settings.spectral_radius


def _newmark(ss, settings: MbsSettings) -> None:
    """Newmark with numerical damping (beta 0.3025, gamma 0.6), index-3
    constraints. The trapezoidal rule (index 2) is not offered: Exudyn's
    sliding joint has no index-2 form and the solve aborts at the first step."""
    ss.timeIntegration.generalizedAlpha.useNewmark = True
    ss.timeIntegration.generalizedAlpha.newmarkBeta = 0.3025
    ss.timeIntegration.generalizedAlpha.newmarkGamma = 0.6


#: Integrator name (ropeway_spec.scenario.MBS_INTEGRATORS) -> Exudyn solver type
#: and the function that sets its parameters.
INTEGRATORS: dict[str, tuple[object, Callable]] = {
    "generalized_alpha": (exu.DynamicSolverType.GeneralizedAlpha, _generalized_alpha),
    "newmark": (exu.DynamicSolverType.GeneralizedAlpha, _newmark),
}


def _common() -> Any:
    ss = exu.SimulationSettings()
    ss.show.computationTime = False
    ss.show.statistics = False
    ss.solution.file.write = False
    ss.solution.sensors.writeHeader = False
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    return ss


def static_settings(settings: MbsSettings) -> Any:
    """Settings of the static solve (sensors off: results are read directly)."""
    ss = _common()
    ss.solution.sensors.writePeriod = 1.0e9
    ss.staticSolver.numberOfLoadSteps = settings.static_load_steps
    # off on the earlier chord-x mesh: there the stabilized Newton reached a wrong equilibrium (a 220 m rope
    # rising 30 m, 20 % of the deflection off the exact string) where the plain one fails
    ss.staticSolver.stabilizerODE2term = settings.static_stabilizer if settings.material_mesh else 0.0
    ss.staticSolver.newton.relativeTolerance = settings.static_rtol
    ss.staticSolver.newton.absoluteTolerance = 1.0e-10
    ss.staticSolver.newton.maxIterations = 50
    ss.staticSolver.verboseMode = 1
    return ss


#: Newton iterations of a dynamic step before it fails (Exudyn's default 25). A step that converges within 25
#: is the same step; battery4's mass cabin, carrying its mass from the left anchor, took more at 1e-5 on its
#: first step (1.5e-5 after 25) and the run failed there.
NEWTON_MAX_ITERATIONS = 50


def dynamic_settings(settings: MbsSettings, start: float, end: float, write_period: float) -> Any:
    """Settings of one dynamic segment [start, end] with fixed step ``settings.step``."""
    ss = _common()
    ti = ss.timeIntegration
    ti.startTime, ti.endTime = start, end
    ti.numberOfSteps = max(1, round((end - start) / settings.step))
    ti.newton.relativeTolerance = settings.newton_rtol
    ti.newton.absoluteTolerance = 1.0e-8
    ti.newton.maxIterations = NEWTON_MAX_ITERATIONS
    ti.newton.useModifiedNewton = True
    ti.newton.modifiedNewtonContractivity = settings.jacobian_contractivity
    ss.linearSolver.reuseAnalyzedPattern = settings.reuse_pattern
    ti.adaptiveStep = False
    ti.verboseMode = 1
    ss.solution.sensors.writePeriod = write_period
    INTEGRATORS[settings.integrator][1](ss, settings)
    return ss


def solve_static(mbs, ss) -> str:
    """Exudyn's static solve; raises SolverError with its message on failure."""
    return _call(lambda: mbs.SolveStatic(ss), "static solver")


def solve_dynamic(mbs, ss, integrator: str, progress: Callable[[float], object] | None = None) -> str:
    """Exudyn's dynamic solve, ``progress(t)`` called before every step (s);
    raises SolverError with Exudyn's message on failure.

    SIGINT and SIGTERM during the solve stop it at the next step and end in
    KeyboardInterrupt (exit 130) or SystemExit(143), never in SolverError:
    Exudyn's C++ loop runs no Python signal handler by itself, so the
    pre-step function is where a caught signal is seen."""
    solver_type = INTEGRATORS[integrator][0]
    caught: list[int] = []

    def pre_step(mbs, t: float) -> bool:
        if progress is not None:
            progress(t)
        return not caught  # False stops Exudyn's time loop

    mbs.SetPreStepUserFunction(pre_step)
    previous = _catch_signals(caught)
    try:
        return _call(lambda: mbs.SolveDynamic(ss, solverType=solver_type), f"{integrator} integrator")
    except SolverError:
        if not caught:
            raise
        return ""
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
        if caught:
            _raise_for(caught[0])


def _catch_signals(caught: list[int]) -> dict:
    """Record SIGINT and SIGTERM in ``caught`` instead of acting on them;
    returns the previous handlers. A signal the process ignores stays
    ignored, and off the main thread (where Python allows no handler)
    nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    previous = {}
    for number in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(number) != signal.SIG_IGN:
            previous[number] = signal.signal(number, lambda signum, frame: caught.append(signum))
    return previous


def _raise_for(number: int) -> None:
    """The exception a caught signal ends the run with."""
    if number == signal.SIGINT:
        raise KeyboardInterrupt
    raise SystemExit(128 + number)


def statistics(mbs) -> dict:
    """Newton and Jacobian counts of the last dynamic solve (when Exudyn kept them)."""
    solver = mbs.sys.get("dynamicSolver") if hasattr(mbs, "sys") else None
    counts = getattr(solver, "it", None)
    names = ("newtonStepsCount", "newtonJacobiCount", "rejectedModifiedNewtonSteps", "discontinuousIterationsCount")
    return {name: int(getattr(counts, name)) for name in names if hasattr(counts, name)}


def _call(run: Callable[[], bool], what: str) -> str:
    with captured_stdout() as text:
        try:
            ok = run()
        except Exception as exc:  # Exudyn raises its own SolverError / RuntimeError
            ok, error = False, str(exc)
        else:
            error = ""
    log = "".join(text)
    sys.stdout.write(log)  # passed on: the caller decides where it goes (solver.log or the terminal)
    if not ok:
        raise SolverError(f"Exudyn {what} failed: {_essence(log) or error}")
    return log


def _essence(log: str) -> str:
    """Exudyn's own failure lines, condensed to one line."""
    keys = ("fail", "error", "not converge", "stop", "singular", "terminated")
    lines = [ln.strip() for ln in log.splitlines() if any(k in ln.lower() for k in keys)]
    return " | ".join(dict.fromkeys(lines))[-600:]
