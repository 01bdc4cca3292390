"""Writing a run's files: static.json, timeseries.csv, summary.json, figures.

Everything is first written into a staging folder beside the output folder
and then moved into place file by file with ``os.replace``, so a failing run
leaves nothing behind and a reader never sees half a file.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from validation.provenance import provenance
from ropeway_spec.results import DynamicResult, StaticResult
from ropeway_spec.scenario import Scenario
from validation.signals import liftoff_intervals, peak

#: static.json keys left out of the summary's static block (the grid and its deflection).
STATIC_GRID = ("x", "w", "wall_time_s")


@contextlib.contextmanager
def staged_output(out_dir: Path) -> Iterator[Path]:
    """Yield a staging folder; on success move its files into ``out_dir``.

    On an exception the staging folder is removed and ``out_dir`` is left as
    it was (not even created).
    """
    out_dir = Path(out_dir).resolve()  # absolute: paths built on the stage stay valid whatever the cwd
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.staging-", dir=out_dir.parent))
    try:
        yield stage
        out_dir.mkdir(parents=True, exist_ok=True)
        for path in sorted(stage.rglob("*")):
            target = out_dir / path.relative_to(stage)
            if path.is_dir():
                target.mkdir(exist_ok=True)
            else:
                os.replace(path, target)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def write_json(path: Path, data: Any) -> None:
    """Write JSON (non-finite floats as null)."""
    path.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n")


def write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    """Write equal-length columns as CSV with a header line."""
    names = list(columns)
    table = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    buffer = io.StringIO()
    np.savetxt(buffer, table, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    path.write_text(buffer.getvalue())


def static_block(static: StaticResult) -> dict[str, Any]:
    """The static result without its grid arrays, for summaries."""
    full = static.to_dict()
    return {key: value for key, value in full.items() if key not in STATIC_GRID}


def summary(scenario: Scenario, static: StaticResult, dynamic: DynamicResult | None, command: str) -> dict[str, Any]:
    """The summary.json content of a run."""
    data: dict[str, Any] = {
        "model": static.model,
        "command": command,
        "scenario_name": scenario.name,
        "scenario_hash": scenario.hash(),
        "scenario": scenario.to_dict(),
        "static": static_block(static),
        "wall_time_s": dynamic.wall_time_s if dynamic else static.wall_time_s,
        "solver": dynamic.solver if dynamic else static.solver,
        **provenance(),
    }
    if dynamic is not None:
        columns = dynamic.columns(with_rocker=scenario.support.type == "rocker")
        columns["cabin_force"] = dynamic.cabin_force
        data["peaks"] = {name: peak(dynamic.t, values) for name, values in columns.items() if name != "t"}
        data["liftoff"] = {
            f"sheave{i + 1}": liftoff_intervals(dynamic.t, dynamic.sheave_forces[:, i])
            for i in range(dynamic.sheave_forces.shape[1])
        }
    return data


def write_run(
    out_dir: Path,
    scenario: Scenario,
    static: StaticResult,
    dynamic: DynamicResult | None,
    command: str,
    figures: bool = True,
    log_text: str | None = None,
) -> None:
    """Write all files of a run into ``out_dir`` atomically."""
    from validation import plots  # matplotlib only when files are written

    with staged_output(out_dir) as stage:
        write_json(stage / "static.json", _finite(static.to_dict()))
        if dynamic is not None:
            write_csv(stage / "timeseries.csv", dynamic.columns(
                with_rocker=scenario.support.type == "rocker",
                with_cabin_force=scenario.cabin.load in ("mass", "oscillator")))
        write_json(stage / "summary.json", _finite(summary(scenario, static, dynamic, command)))
        if log_text is not None:
            (stage / "solver.log").write_text(log_text)
        if figures:
            plots.save_run_figures(stage, scenario, static, dynamic)


def _finite(value: Any) -> Any:
    """Replace non-finite floats by None so the JSON stays standard."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value
