"""``kind = "fit"``: identify parameters from measured signals by least squares on the cluster.

``[study.fit] measured = "FILE.csv"`` has a column ``t`` (s, its own grid)
and any subset of the timeseries.csv columns; ``signals`` chooses which are
fitted (default: all but t). The residual of a parameter vector p is
(model - measured) / scale per signal on the measured grid, scale = the
standard deviation of the measured signal, so every signal weighs alike.
scipy.optimize.least_squares works in u = p / p0 (p0 the initial values);
each Jacobian is a forward difference whose perturbed runs go to the
cluster together (workers compute the residuals; only they travel back).

Confidence intervals: with J the Jacobian at the optimum, m residuals and n
parameters, s^2 = |r|^2 / (m - n), cov(u) = s^2 (J^T J)^-1, and the 95 %
interval is +- t_{0.975, m-n} sqrt(cov_ii) p0_i.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ropeway_spec.errors import ScenarioError, SolverError
from studies import design
from studies.design import Run, run_key
from studies.engine import Engine, EngineStats
from studies.spec import Study


@dataclass
class Outcome:
    """The fitted parameters with their intervals, the runs and the data for the overlay."""

    runs: list[Run] = field(default_factory=list)
    rows: dict[str, dict[str, Any]] = field(default_factory=dict)
    keys: list[str] = field(default_factory=list)
    initial: np.ndarray = field(default_factory=lambda: np.zeros(0))
    fitted: np.ndarray = field(default_factory=lambda: np.zeros(0))
    half_width: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """95 % confidence half-widths, in the parameters' units."""
    cost: float = math.nan
    evaluations: int = 0
    message: str = ""
    measured: dict[str, Any] = field(default_factory=dict)


def read_measured(path: Path, signals: list[str] | None) -> dict[str, Any]:
    """The measured CSV: {"t": times, "signals": {name: values}, "scale": {name: std}}."""
    try:
        with open(path, newline="") as handle:
            reader = csv.DictReader(handle)
            columns: dict[str, list[float]] = {name: [] for name in reader.fieldnames or []}
            for line in reader:
                for name in columns:
                    columns[name].append(float(line[name]))
    except FileNotFoundError:
        raise ScenarioError(f"study.fit.measured: file {path} does not exist") from None
    except (ValueError, TypeError) as exc:
        raise ScenarioError(f"study.fit.measured: {path}: not a numeric CSV ({exc})") from None
    if "t" not in columns:
        raise ScenarioError(f"study.fit.measured: {path} has no column t")
    names = signals or [n for n in columns if n != "t"]
    missing = [n for n in names if n not in columns]
    if missing or not names:
        raise ScenarioError(f"study.fit.signals: {missing or 'none'} not among the columns of {path}")
    data = {n: np.asarray(columns[n]) for n in names}
    scale = {n: float(np.std(v)) or 1.0 for n, v in data.items()}
    return {"t": columns["t"], "signals": {n: v.tolist() for n, v in data.items()}, "scale": scale}


def prepare(study: Study) -> dict[str, Any]:
    """The measured data, checked against the scenario's columns and duration (bad input before any run)."""
    path = Path(study.fit["measured"])
    if not path.is_absolute():
        path = Path(study.source).parent / path
    measured = read_measured(path, study.fit.get("signals"))
    base = design.resolve(study, {p.key: _initial(study, p) for p in study.parameters})
    probe = [
        "t",
        "cabin_x",
        "cabin_y",
        "rope_w_at_cabin",
        "rocker_angle",
        *(f"sheave{i + 1}_force" for i in range(base.sheave_count)),
        *(f"w_at_{x:g}" for x in base.output.probes),
    ]
    unknown = [n for n in measured["signals"] if n not in probe]
    if unknown:
        raise ScenarioError(f"study.fit.signals: {unknown[0]!r} is not a timeseries.csv column of this scenario")
    if max(measured["t"]) > base.simulation.duration + 1e-9:
        raise ScenarioError("study.fit.measured: the measured times go beyond simulation.duration")
    if not study.parameters:
        raise ScenarioError("study.parameter: a fit needs at least one parameter")
    return measured


def _initial(study: Study, p: Any) -> float:
    if not math.isnan(p.initial):
        return p.initial
    data: Any = study.scenario.to_dict()
    for part in p.key.split("."):
        data = data[part]
    return float(data)


class Residuals:
    """u -> residual vector through the engine; the Jacobian's columns computed together."""

    def __init__(self, study: Study, engine: Engine, measured: dict[str, Any], p0: np.ndarray, step: float):
        self.study, self.engine, self.measured, self.p0, self.step = study, engine, measured, p0, step
        self.outcome = Outcome(measured=measured)
        self.extra = {"measured": design.data_digest(measured)}

    def _runs(self, us: list[np.ndarray]) -> list[Run]:
        runs: list[Run] = []
        for u in us:
            point = {p.key: float(v) for p, v in zip(self.study.parameters, u * self.p0)}
            scenario = design.resolve(self.study, point)
            run = Run(len(self.outcome.runs) + len(runs), tuple(point.items()), self.study.models[0], scenario)
            run.__dict__["key"] = run_key(run.model, scenario, self.extra)  # the measured data are in the key
            runs.append(run)
        return runs

    def many(self, us: list[np.ndarray]) -> list[np.ndarray]:
        """Residual vectors of several parameter vectors, run together."""
        runs = self._runs(us)
        rows = self.engine.rows(runs, None, self.measured)
        self.outcome.runs += runs
        self.outcome.rows |= rows
        out = []
        for run in runs:
            row = rows[run.key]
            if row["status"] != "ok":
                raise SolverError(f"fit: the run at {dict(run.point)} failed: {row['message']}")
            out.append(np.asarray(row["residuals"], dtype=float))
        return out

    def fun(self, u: np.ndarray) -> np.ndarray:
        """The residual at u."""
        self.outcome.evaluations += 1
        return self.many([np.asarray(u)])[0]

    def jac(self, u: np.ndarray) -> np.ndarray:
        """Forward-difference Jacobian, the n perturbed runs and the base run at once (the base is stored)."""
        u = np.asarray(u, dtype=float)
        steps = self.step * np.maximum(np.abs(u), 1.0)
        shifted = [u + np.eye(len(u))[i] * steps[i] for i in range(len(u))]
        base, *columns = self.many([u, *shifted])
        return np.column_stack([(c - base) / h for c, h in zip(columns, steps)])


def execute(study: Study, measured: dict[str, Any], engine: Engine, series_root: Path | None) -> Outcome:
    """least_squares from the initial values within the bounds; intervals from the final Jacobian."""
    from scipy import stats
    from scipy.optimize import least_squares

    p0 = np.array([_initial(study, p) for p in study.parameters])
    if np.any(p0 == 0):
        raise ScenarioError("study.parameter.initial: a fit needs non-zero initial values (it scales by them)")
    res = Residuals(study, engine, measured, p0, float(study.fit.get("diff_step", 1e-3)))
    low = np.array([p.low for p in study.parameters]) / p0
    high = np.array([p.high for p in study.parameters]) / p0
    lo, hi = np.minimum(low, high), np.maximum(low, high)
    fit = least_squares(
        res.fun,
        np.clip(np.ones(len(p0)), lo, hi),
        jac=res.jac,
        bounds=(lo, hi),
        max_nfev=int(study.fit.get("max_nfev", 30)),
        x_scale="jac",
    )
    out = res.outcome
    m, n = len(fit.fun), len(p0)
    jac = res.jac(fit.x)
    s2 = float(fit.fun @ fit.fun) / max(m - n, 1)
    cov = s2 * np.linalg.pinv(jac.T @ jac)
    t = stats.t.ppf(0.975, max(m - n, 1))
    out.keys = [p.key for p in study.parameters]
    out.initial, out.fitted = p0, fit.x * p0
    out.half_width = t * np.sqrt(np.maximum(np.diag(cov), 0.0)) * np.abs(p0)
    out.cost, out.message = float(fit.cost), str(fit.message)
    return out


def write(study: Study, outcome: Outcome, out: Path, stats: EngineStats, command_line: str, wall: float) -> None:
    """runs.csv of every evaluation, study.json with the parameters and intervals, study.html with the overlay."""
    from studies import fit_report, report

    fitted = {
        k: {"initial": float(a), "fitted": float(b), "ci95_half_width": float(c)}
        for k, a, b, c in zip(outcome.keys, outcome.initial, outcome.fitted, outcome.half_width)
    }
    report.write_evaluations(
        out,
        study,
        outcome.runs,
        outcome.rows,
        outcome.keys,
        (stats, command_line, wall),
        lambda stage: fit_report.section(stage, study, outcome),
        {"fit": fitted, "cost": outcome.cost, "optimiser_message": outcome.message, "evaluations": outcome.evaluations},
    )
