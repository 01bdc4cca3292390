"""``kind = "optimise"``: the rocker design by differential evolution on the cluster.

The objective of a design x (the study's parameters) is the largest 20 Hz
filtered dynamic factor over the sheaves and the speeds of
``[study.optimise] speeds``, plus ``liftoff_penalty`` x (1 + lift-off time in
s) when any sheave lifts off (the constraint "no lift-off" as a penalty); a
failed run counts FAILED_OBJECTIVE. scipy.optimize.differential_evolution
evaluates each generation through ``workers=``, here a map that submits
every candidate's runs to the cluster at once (updating="deferred",
polish=False: every evaluation goes through the map). Rows are stored like
any study's, so a killed optimisation replays its seeded generations from the
store and resumes where it stopped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ropeway_spec.errors import ScenarioError
from studies import design
from studies.design import Run
from studies.engine import Engine, EngineStats
from studies.spec import Study

FAILED_OBJECTIVE = 10.0
DEFAULTS = {
    "speeds": [10.0, 20.0, 30.0],
    "popsize": 5,
    "maxiter": 10,
    "seed": 1,
    "tol": 0.01,
    "liftoff_penalty": 1.0,
    "sweep": 7,
}


@dataclass
class Outcome:
    """Everything the report of an optimisation needs."""

    runs: list[Run] = field(default_factory=list)
    rows: dict[str, dict[str, Any]] = field(default_factory=dict)
    history: list[float] = field(default_factory=list)
    """Best objective after each generation."""
    best: dict[str, float] = field(default_factory=dict)
    best_objective: float = math.nan
    reference: dict[str, float] = field(default_factory=dict)
    reference_objective: float = math.nan
    sweep: dict[str, list[tuple[float, float]]] = field(default_factory=dict)
    """Per parameter: (value, objective) along a line through the optimum."""
    check: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    """"reference" / "optimum": the check model's rows at every speed."""
    message: str = ""


def options(study: Study) -> dict[str, Any]:
    """The [study.optimise] settings with defaults."""
    opts: dict[str, Any] = DEFAULTS | study.optimise
    if not opts["speeds"] or not all(isinstance(v, int | float) and v > 0 for v in opts["speeds"]):
        raise ScenarioError("study.optimise.speeds: expected a non-empty array of speeds > 0 m/s")
    for key in ("popsize", "maxiter", "sweep"):
        if isinstance(opts[key], bool) or not isinstance(opts[key], int) or opts[key] < 1:
            raise ScenarioError(f"study.optimise.{key}: expected an integer >= 1, got {opts[key]!r}")
    return opts


def points_of(study: Study, x: np.ndarray, speeds: list[float]) -> list[dict[str, Any]]:
    """The design points of one candidate: its parameters at every speed."""
    values = {p.key: float(v) for p, v in zip(study.parameters, x)}
    return [values | {"cabin.speed": float(v)} for v in speeds]


def prepare(study: Study) -> dict[str, Any]:
    """Check the options and that the corners of the bounds resolve (bad input before anything runs)."""
    opts = options(study)
    low = np.array([p.low for p in study.parameters])
    high = np.array([p.high for p in study.parameters])
    for corner in (low, high):
        for point in points_of(study, corner, opts["speeds"]):
            design.resolve(study, point)
    return opts


def objective(rows: list[dict[str, Any]], penalty: float) -> float:
    """Largest filtered dynamic factor over sheaves and speeds, plus the lift-off penalty."""
    if any(r["status"] != "ok" for r in rows):
        return FAILED_OBJECTIVE
    factors = [v for r in rows for k, v in r["metrics"].items() if k.startswith("dynamic_factor_sheave")]
    lifted = sum(v or 0.0 for r in rows for k, v in r["metrics"].items() if k.startswith("liftoff_time_sheave"))
    worst = max((f for f in factors if f is not None), default=FAILED_OBJECTIVE)
    return float(worst + (penalty * (1.0 + lifted) if lifted > 0 else 0.0))


class Evaluator:
    """Candidates -> objectives through the engine; keeps every run and the history."""

    def __init__(self, study: Study, engine: Engine, opts: dict[str, Any], series_root: Path | None):
        self.study, self.engine, self.opts, self.series_root = study, engine, opts, series_root
        self.outcome = Outcome()
        self.index = 0

    def runs_of(self, x: np.ndarray, models: tuple[str, ...] | None = None) -> list[Run]:
        """The runs of one candidate (its speeds), numbered on."""
        out = []
        for point in points_of(self.study, x, self.opts["speeds"]):
            scenario = design.resolve(self.study, point)
            out += [Run(self.index, tuple(point.items()), m, scenario) for m in (models or self.study.models[:1])]
            self.index += 1
        return out

    def evaluate(self, xs: list[np.ndarray]) -> list[float]:
        """Objectives of many candidates, their runs computed together."""
        groups = [self.runs_of(np.asarray(x)) for x in xs]
        flat = [r for g in groups for r in g]
        rows = self.engine.rows(flat, self.series_root)
        self.outcome.runs += flat
        self.outcome.rows |= rows
        return [objective([rows[r.key] for r in g], self.opts["liftoff_penalty"]) for g in groups]

    def map(self, func: Any, iterable: Any) -> list[float]:
        """differential_evolution's ``workers``: one generation at once on the cluster."""
        values = self.evaluate(list(iterable))
        best = min([*self.outcome.history[-1:], *values])
        self.outcome.history.append(float(best))
        return values


def execute(study: Study, opts: dict[str, Any], engine: Engine, series_root: Path | None) -> Outcome:
    """Run the optimisation, the reference design, a sweep through the optimum and the check model."""
    from scipy.optimize import differential_evolution

    ev = Evaluator(study, engine, opts, series_root)
    bounds = [(p.low, p.high) for p in study.parameters]
    result = differential_evolution(
        lambda x: 0.0,
        bounds,
        workers=ev.map,
        updating="deferred",
        polish=False,
        popsize=opts["popsize"],
        maxiter=opts["maxiter"],
        seed=opts["seed"],
        tol=opts["tol"],
        init="sobol",
    )
    out = ev.outcome
    out.message = str(result.message)
    keys = [p.key for p in study.parameters]
    out.best = dict(zip(keys, map(float, result.x)))
    ref_x = np.array([float(_value(study.scenario.to_dict(), k)) for k in keys])
    out.reference = dict(zip(keys, map(float, ref_x)))
    out.best_objective, out.reference_objective = ev.evaluate([result.x, ref_x])
    out.best_objective = float(min(out.best_objective, result.fun))
    out.sweep = _sweep(study, ev, np.asarray(result.x), opts["sweep"])
    check = study.check_model
    if check:
        for name, x in (("reference", ref_x), ("optimum", np.asarray(result.x))):
            runs = ev.runs_of(x, (check,))
            rows = engine.rows(runs, series_root)
            out.runs += runs
            out.rows |= rows
            out.check[name] = [rows[r.key] | {"speed": dict(r.point)["cabin.speed"]} for r in runs]
    return out


def _sweep(study: Study, ev: Evaluator, best: np.ndarray, count: int) -> dict[str, list[tuple[float, float]]]:
    """Objective along each parameter's whole range through the optimum (others held)."""
    lines: dict[str, list[tuple[float, float]]] = {}
    candidates, labels = [], []
    for i, p in enumerate(study.parameters):
        for v in np.linspace(p.low, p.high, count):
            x = best.copy()
            x[i] = v
            candidates.append(x)
            labels.append((p.key, float(v)))
    values = ev.evaluate(candidates)
    for (key, v), f in zip(labels, values):
        lines.setdefault(key, []).append((v, f))
    return lines


def _value(data: dict[str, Any], key: str) -> Any:
    for part in key.split("."):
        data = data[part]
    return data


def write(study: Study, outcome: Outcome, out: Path, stats: EngineStats, command_line: str, wall: float) -> None:
    """runs.csv (every evaluation), study.json (optimum, history), study.html with the optimisation section."""
    from studies import optimise_report, report

    report.write_evaluations(
        out,
        study,
        outcome.runs,
        outcome.rows,
        [p.key for p in study.parameters] + ["cabin.speed"],
        (stats, command_line, wall),
        lambda stage: optimise_report.section(stage, study, outcome),
        {
            "optimum": outcome.best,
            "optimum_objective": outcome.best_objective,
            "reference": outcome.reference,
            "reference_objective": outcome.reference_objective,
            "history": outcome.history,
            "optimiser_message": outcome.message,
        },
    )
