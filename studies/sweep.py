"""Grid and sample studies: every point once, then the table, figures and report."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from studies import design
from studies.design import Run
from studies.engine import Engine, EngineStats
from studies.spec import Study
from studies.store import runs_csv


@dataclass
class Outcome:
    """The runs of a finished grid or sample and their rows by key."""

    runs: list[Run]
    rows: dict[str, dict[str, Any]]


def parameter_keys(study: Study) -> list[str]:
    """The runs.csv parameter columns, as written in the study."""
    return [p.key for p in study.parameters]


def prepare(study: Study) -> list[Run]:
    """Every run of the design (raises ScenarioError for a point the scenario refuses)."""
    return design.runs(study)


def execute(study: Study, runs: list[Run], engine: Engine, series_root: Path | None) -> Outcome:
    """Compute the missing rows."""
    return Outcome(runs, engine.rows(runs, series_root))


def write(study: Study, outcome: Outcome, out: Path, stats: EngineStats, command_line: str, wall: float) -> None:
    """runs.csv, study.json, study.html and the figures, moved into place together."""
    from studies import report  # matplotlib: only once there is something to draw

    table = runs_csv(outcome.runs, outcome.rows, parameter_keys(study))
    report.write(out, study, outcome.runs, outcome.rows, table, stats, command_line, wall)
