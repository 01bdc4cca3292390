"""What a worker does with one run: solve, reduce to metrics, return the row.

Only the row (a dict of numbers and short strings) travels back; the time
series stay on the worker unless ``series_dir`` asks to write them there as a
single run writes them (timeseries.csv, summary.json).
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from ropeway_spec.console import captured_stdout
from ropeway_spec.errors import ScenarioError, SolverError
from ropeway_spec.family import family
from ropeway_spec.results import DynamicResult
from ropeway_spec.scenario import Scenario, from_dict
from validation.metrics import run_metrics

#: Longest failure message kept in a row, characters.
MESSAGE_CHARS = 400


def run_row(
    model: str, scenario_data: dict[str, Any], series_dir: str | None = None, measured: dict[str, Any] | None = None
) -> dict[str, Any]:
    """Solve one run and return its row: status, message, metrics, wall_time_s, worker.

    ``measured`` (fit): {"t": times, "signals": {column: values}, "scale": {column: s}}; the
    row then carries ``residuals``, the scaled differences model - measured on its grid.
    A failing solve is a row with status "failed" and the solver's message; it never raises.
    """
    start = time.perf_counter()
    row: dict[str, Any] = {"status": "ok", "message": "", "worker": f"{socket.gethostname()}:{os.getpid()}"}
    try:
        scenario = from_dict(scenario_data, source=scenario_data.get("name", "scenario"))
        result = simulate(model, scenario)
        row["metrics"] = run_metrics(result, scenario)
        if measured is not None:
            row["residuals"] = residuals(result, scenario, measured).tolist()
        if series_dir is not None:
            _write_series(Path(series_dir), scenario, result)
    except (SolverError, ScenarioError) as exc:
        row.update(status="failed", message=_one_line(str(exc)))
    except Exception as exc:  # a model bug: a failed row with its cause, not a dead study
        row.update(
            status="failed", message=_one_line(f"{type(exc).__name__}: {exc}"), traceback=traceback.format_exc(limit=-4)
        )
    row["wall_time_s"] = time.perf_counter() - start
    return row


def simulate(model: str, scenario: Scenario) -> DynamicResult:
    """One dynamic run in this process; the multibody solver's console output is swallowed."""
    module = family(model).load()
    with captured_stdout(enabled=model == "mbs"):
        return module.simulate(scenario)


def residuals(result: DynamicResult, scenario: Scenario, measured: dict[str, Any]) -> np.ndarray:
    """(model - measured) / scale for each measured signal on its own time grid, concatenated."""
    columns = result.columns(with_rocker=scenario.support.type == "rocker")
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
