"""The Galerkin parts of ``ropeway bench``: compiled against numpy steps, the N scaling, the plain series.

- :func:`kernel_gain`: the reference scenario with the compiled "modal" steps
  (galerkin.kernel = numba, the default) and the numpy reference steps, run
  in turn (A B A B ...) so that a drift of the machine's speed hits both, and
  the ratio of the medians of the wall times ``simulate()`` reports.
- :func:`scaling`: the default solver at N = 32 .. 1024 modes: median wall
  time, steps, time per step and mode, and the error of the sheave forces and
  the deflections against the finest level (max difference over the run
  relative to the signal's peak).
- :func:`plain_gain`: the default against the plain solve_ivp path (RK45,
  no residual flexibility) at PLAIN_MODES, where it reaches the default's
  errors, in one run, both with their errors against the converged answer
  (the default at 4096 modes; the scaling table's metric) and the ratio of
  their wall times.

The peak memory of a reference run is measured by ropeway_xcheck.bench (one place for every model).
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence

import numpy as np

from ropeway_spec.console import captured_stdout
from ropeway_spec.family import family
from ropeway_spec.scenario import load_scenario

#: Mode counts of the scaling table (the last is the finest level).
SCALING_MODES = (32, 64, 128, 256, 512, 1024)
#: Modes of the plain RK45 row of :func:`plain_gain`: the fewest of the scaling levels at which
#: the plain series reaches the default's errors (128 modes) against 4096 modes of the default
#: (README, "Galerkin speed": 4.2 % / 0.21 % at 1024 against the default's 4.7 % / 0.27 %; at 512
#: still 10 % / 0.54 %). One RK45 run with the compiled right-hand side takes about half a minute.
PLAIN_MODES = 1024
#: The converged answer of :func:`plain_gain`: the default at 1024 modes is itself
#: 3 % (sheave forces) from 4096, as far as the default at 128, so a finer one.
CONVERGED_MODES = 4096


def _simulate(overrides: Sequence[str]):
    """One Galerkin run of the reference scenario with overrides, its console output captured."""
    with captured_stdout():
        return family("galerkin").load().simulate(load_scenario("reference", list(overrides)))


def kernel_gain(repeat: int) -> None:
    """Print the compiled and the numpy "modal" steps side by side and their ratio."""
    rows: dict[str, list[float]] = {"numba": [], "numpy": []}
    for kernel in rows:  # warm-up: imports, compilation or the on-disk cache
        _simulate([f"galerkin.kernel={kernel}"])
    for _ in range(repeat):
        for kernel, times in rows.items():
            times.append(_simulate([f"galerkin.kernel={kernel}"]).wall_time_s)
    fast, slow = (statistics.median(rows[k]) for k in ("numba", "numpy"))
    print("\nGalerkin reference (128 modes, residual flexibility, 5 s): compiled against numpy modal steps")
    print(f"  galerkin.kernel=numba  {fast:8.3f} s   (runs {', '.join(f'{t:.3f}' for t in rows['numba'])})")
    print(f"  galerkin.kernel=numpy  {slow:8.3f} s   (runs {', '.join(f'{t:.3f}' for t in rows['numpy'])})")
    print(f"  ratio numpy / numba    {slow / fast:8.1f} x")


def plain_gain(repeat: int, plain_modes: int = PLAIN_MODES) -> None:
    """Print the default and the plain RK45 series side by side: time, errors, ratio.

    The default runs ``repeat`` times after a warm-up (median), the plain RK45
    run once (it takes minutes); errors are those of the scaling table against
    CONVERGED_MODES modes of the default.
    """
    plain = [f"galerkin.modes={plain_modes}", "galerkin.solver=RK45", "galerkin.residual_flexibility=false"]
    _simulate([])  # warm-up
    runs = [_simulate([]) for _ in range(repeat)]
    slow = _simulate(plain)
    fine = _simulate([f"galerkin.modes={CONVERGED_MODES}"])
    fast = statistics.median(r.wall_time_s for r in runs)
    print(
        f"\nGalerkin reference (5 s): the default against the plain RK45 series (errors against N = {CONVERGED_MODES})"
    )
    print(f"  {'setting':52} {'total [s]':>10} {'x real time':>12} {'sheave F err':>13} {'deflection err':>15}")
    for label, result, wall in (
        ("128 modes, residual flexibility, modal (default)", runs[-1], fast),
        (f"{plain_modes} modes, plain series, RK45 rtol 1e-6 (one run)", slow, slow.wall_time_s),
    ):
        errors = (_error(result.sheave_forces, fine.sheave_forces), _error(result.probe_w, fine.probe_w))
        duration = float(result.t[-1] - result.t[0])
        print(f"  {label:52} {wall:10.3f} {duration / wall:12.2f} {errors[0]:13.2e} {errors[1]:15.2e}")
    print(
        f"  ratio plain RK45 / default {slow.wall_time_s / fast:8.1f} x (the same model, errors as listed)", flush=True
    )


def _error(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| over the run relative to max |b|."""
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def scaling(repeat: int, modes: Sequence[int] = SCALING_MODES) -> None:
    """Print time per run and the error against the finest level for each mode count."""
    results, times = {}, {}
    for n in modes:
        runs = [_simulate([f"galerkin.modes={n}"]) for _ in range(repeat + (n == modes[0]))]  # warm the first
        results[n] = runs[-1]
        times[n] = statistics.median(r.wall_time_s for r in runs[-repeat:])
    finest = results[modes[-1]]
    print(f"\nGalerkin scaling (reference scenario, default solver; errors against N = {modes[-1]})")
    print(
        f"{'modes':>6} {'total [s]':>10} {'steps':>7} {'us/step':>9} {'ns/step/mode':>13} "
        f"{'sheave F err':>13} {'deflection err':>15}"
    )
    for n in modes:
        r, steps = results[n], results[n].solver["steps"]
        per_step = (times[n] - r.static.wall_time_s) / steps
        errors = (_error(r.sheave_forces, finest.sheave_forces), _error(r.probe_w, finest.probe_w))
        shown = ("-", "-") if n == modes[-1] else tuple(f"{e:.2e}" for e in errors)
        print(
            f"{n:6d} {times[n]:10.3f} {steps:7d} {per_step * 1e6:9.1f} {per_step / n * 1e9:13.1f} "
            f"{shown[0]:>13} {shown[1]:>15}",
            flush=True,
        )
