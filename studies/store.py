"""The rows of a study, one JSON file per finished run, and the runs.csv built from them.

A row is stored the moment its run finishes, as ``DIR/rows/<key>.json``
written to a temporary name and moved into place, so a killed study keeps
every finished run and never a half-written one. Running the study again
finds them by key and computes only the missing runs.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path
from typing import Any

from studies.design import Job, Run


def atomic_write(path: Path, text: str, make_folder: bool = True) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and os.replace."""
    if make_folder:
        path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


class RowStore:
    """Finished rows of a study in ``folder`` (``DIR/rows``)."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self._made = False

    def path(self, key: str) -> Path:
        """The file of a run's row."""
        return self.folder / f"{key}.json"

    def load(self, key: str) -> dict[str, Any] | None:
        """The stored row of a run, or None (a damaged file counts as missing)."""
        try:
            return json.loads(self.path(key).read_text())
        except (FileNotFoundError, json.JSONDecodeError):
            return None

    def store(self, run: Job, row: dict[str, Any]) -> dict[str, Any]:
        """Store a finished run's row with its point, model and key; returns the stored row."""
        full = {
            "key": run.key,
            "index": run.index,
            "point": dict(run.point),
            "model": run.model,
            "scenario_hash": run.scenario_hash,
            **row,
        }
        text = json.dumps(_finite(full), indent=1) + "\n"
        atomic_write(self.path(run.key), text, make_folder=not self._made)
        self._made = True
        return json.loads(text)  # as a later resume reads it: the same table either way


def metric_names(rows: list[dict[str, Any]]) -> list[str]:
    """Metric columns in first-seen order over the rows."""
    names: dict[str, None] = {}
    for row in rows:
        names |= dict.fromkeys(row.get("metrics", {}))
    return list(names)


def runs_csv(runs: list[Run], rows: dict[str, dict[str, Any]], parameter_keys: list[str]) -> str:
    """runs.csv: the parameter keys as written, model, status, message, the metrics, wall_time_s.

    One line per run that has a row, in design order; missing metrics (a
    failed run) are empty cells.
    """
    present = [rows[r.key] for r in runs if r.key in rows]
    metrics = metric_names(present)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([*parameter_keys, "model", "status", "message", *metrics, "wall_time_s"])
    for run in runs:
        row = rows.get(run.key)
        if row is None:
            continue
        values = row.get("metrics", {})
        point = dict(run.point)
        writer.writerow(
            [
                *(_cell(point.get(k)) for k in parameter_keys),
                run.model,
                row["status"],
                row["message"],
                *(_cell(values[m]) if m in values else "" for m in metrics),
                f"{row['wall_time_s']:.4f}",
            ]
        )
    return buffer.getvalue()


def _cell(value: Any) -> str:
    if value is None:  # a non-finite metric, stored as null
        return "nan"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return str(value)


def _finite(value: Any) -> Any:
    """Non-finite floats as None, so the JSON stays standard (read back as nan by the report)."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
