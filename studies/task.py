"""What a worker does with one run: solve, reduce to metrics, return the row.

Only the row (a dict of numbers and short strings) travels back; the time
series stay on the worker unless ``series_dir`` asks to write them there as a
single run writes them (timeseries.csv, summary.json). The scenario arrives
as the resolved (already checked) :class:`Scenario` itself, pickled by Dask:
no second validation on the worker. One Dask task runs one or more runs
(:func:`run_rows`, see studies.engine.TASK_S).
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from cableway.params import Cableway
from ropeway_spec.console import captured_stdout
from ropeway_spec.errors import ScenarioError, SolverError
from ropeway_spec.family import family
from ropeway_spec.results import DynamicResult
from ropeway_spec.scenario import Scenario
from validation.metrics import run_metrics

#: Longest failure message kept in a row, characters.
MESSAGE_CHARS = 400


#: One run of a task: model, resolved scenario, folder for its series (or None).
Item = tuple[str, Scenario | Cableway, str | None]


def run_rows(items: list[Item], measured: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """The rows of several runs in turn (one Dask task; each run as :func:`run_row`)."""
    return [run_row(model, scenario, series_dir, measured) for model, scenario, series_dir in items]


def run_row(
    model: str, scenario: Scenario | Cableway, series_dir: str | None = None, measured: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Solve one run and return its row: status, message, metrics, wall_time_s, cpu_time_s, worker.

    A run of a cable-way family (``cableway-ode``, ``cableway-mbs``; ``scenario`` a
    cableway.params.Cableway) carries its whole ``result`` instead of metrics (a few
    thousand numbers: its study plots the time series). ``measured`` (fit): {"t": times, "signals": {column: values}, "scale": {column: s}}; the
    row then carries ``residuals``, the scaled differences model - measured on its grid.
    A failing solve is a row with status "failed" and the solver's message; it never raises.
    ``wall_time_s`` and ``cpu_time_s`` (this thread's CPU) are s.
    """
    start, cpu = time.perf_counter(), time.thread_time()
    row: dict[str, Any] = {"status": "ok", "message": "", "worker": f"{socket.gethostname()}:{os.getpid()}"}
    try:
        if isinstance(scenario, Cableway):
            row["result"] = simulate(model, scenario).to_dict()
        else:
            row |= _rope_outputs(model, scenario, series_dir, measured)
    except (SolverError, ScenarioError) as exc:
        row.update(status="failed", message=_one_line(str(exc)))
    except Exception as exc:  # a model bug: a failed row with its cause, not a dead study
        row.update(
            status="failed", message=_one_line(f"{type(exc).__name__}: {exc}"), traceback=traceback.format_exc(limit=-4)
        )
    row["wall_time_s"] = time.perf_counter() - start
    row["cpu_time_s"] = time.thread_time() - cpu
    return row


def _rope_outputs(
    model: str, scenario: Scenario, series_dir: str | None, measured: dict[str, Any] | None
) -> dict[str, Any]:
    """The metrics of a rope run (and its residuals for a fit); its series written when asked."""
    result = simulate(model, scenario)
    out: dict[str, Any] = {"metrics": run_metrics(result, scenario)}
    if measured is not None:
        out["residuals"] = residuals(result, scenario, measured).tolist()
    if series_dir is not None:
        _write_series(Path(series_dir), scenario, result)
    return out


def simulate(model: str, scenario: Any) -> Any:
    """One dynamic run in this process (a DynamicResult, a CablewayResult); solvers' console output is
    swallowed."""
    module = family(model).load()
    with captured_stdout(enabled=model != "galerkin"):
        return module.simulate(scenario)


def residuals(result: DynamicResult, scenario: Scenario, measured: dict[str, Any]) -> np.ndarray:
    """(model - measured) / scale for each measured signal on its own time grid, concatenated."""
    columns = result.columns(with_rocker=scenario.one_rocker)
    t = np.asarray(measured["t"], dtype=float)
    parts = []
    for name, values in measured["signals"].items():
        model_values = np.interp(t, result.t, columns[name])
        parts.append((model_values - np.asarray(values, dtype=float)) / float(measured["scale"][name]))
    return np.concatenate(parts)


def _write_series(folder: Path, scenario: Scenario, result: DynamicResult) -> None:
    from validation.outputs import write_run

    write_run(folder, scenario, result.static, result, command="ropeway study", figures=False)


def _one_line(text: str) -> str:
    line = " ".join(text.split())
    return line if len(line) <= MESSAGE_CHARS else line[: MESSAGE_CHARS - 3] + "..."
