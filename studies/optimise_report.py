"""The optimisation's section: optimum against the reference design, convergence, sweep, check model."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from studies import figures
from studies.spec import Study
from validation.report import fmt
from validation.sections import Section, Table


def section(stage: Path, study: Study, outcome: Any) -> Section:
    """Section 2 of an optimisation report."""
    keys = [p.key for p in study.parameters]
    design = Table(
        "Optimum against the reference design (objective: largest 20 Hz filtered dynamic factor over "
        "the sheaves and speeds, plus the lift-off penalty).",
        ["", *keys, "objective"],
        [
            ["reference", *(fmt(outcome.reference[k]) for k in keys), fmt(outcome.reference_objective)],
            ["optimum", *(fmt(outcome.best[k]) for k in keys), fmt(outcome.best_objective)],
            ["bounds", *(f"[{p.low:g}, {p.high:g}]" for p in study.parameters), ""],
        ],
    )
    refs = [_convergence(stage, outcome.history), _sweep(stage, outcome.sweep, outcome.best)]
    tables = [design]
    if outcome.check:
        tables.append(_check_table(outcome))
    intro = (
        f"scipy.optimize.differential_evolution over {', '.join(keys)} with its `workers` mapped onto the "
        f"cluster (one generation at a time), {len(outcome.history)} generations; optimiser: "
        f"{outcome.message}. The speeds of the objective: "
        f"{', '.join(f'{v:g}' for v in study.optimise.get('speeds', []) or [])} m/s."
    )
    return Section("optimise", "2 Optimisation", intro, figures=refs, tables=tables)


def _convergence(stage: Path, history: list[float]):
    fig = Figure(figsize=(8, 3.2), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(np.arange(1, len(history) + 1), history, "o-")
    ax.set_xlabel("generation (the first is the initial population)")
    ax.set_ylabel("best objective")
    ax.grid(True, alpha=0.3)
    return figures.save(
        stage,
        "convergence",
        fig,
        {"generation": np.arange(1, len(history) + 1), "best_objective": np.array(history)},
        "Convergence of the optimiser: the best objective after each generation.",
    )


def _sweep(stage: Path, sweep: dict[str, list[tuple[float, float]]], best: dict[str, float]):
    fig = Figure(figsize=(8, 2.4 * ((len(sweep) + 1) // 2)), layout="constrained")
    axes = np.atleast_1d(fig.subplots((len(sweep) + 1) // 2, 2)).ravel()
    columns: dict[str, np.ndarray] = {}
    for ax, (key, line) in zip(axes, sweep.items()):
        x, y = np.array([p[0] for p in line]), np.array([p[1] for p in line])
        columns[key], columns[f"objective({key})"] = x, y
        ax.plot(x, y, "o-", ms=3)
        ax.axvline(best[key], color="tab:red", ls="--", lw=0.8)
        ax.set_xlabel(key, fontsize=8)
        ax.set_ylabel("objective", fontsize=8)
        ax.grid(True, alpha=0.3)
    for ax in axes[len(sweep) :]:
        ax.set_visible(False)
    return figures.save(
        stage,
        "sweep",
        fig,
        columns,
        "The objective along each parameter's range through the "
        "optimum (red), the other parameters held at the optimum.",
    )


def _check_table(outcome: Any) -> Table:
    rows = []
    main = {}
    for run in outcome.runs:
        row = outcome.rows.get(run.key)
        if row is not None and run.model == "galerkin":
            main[tuple(run.point)] = row
    for name, check_rows in outcome.check.items():
        for row in check_rows:
            factors = [v for k, v in row.get("metrics", {}).items() if k.startswith("dynamic_factor")]
            point = tuple(row["point"].items())
            ref = main.get(point, {}).get("metrics", {})
            ref_factors = [v for k, v in ref.items() if k.startswith("dynamic_factor")]
            rows.append(
                [
                    name,
                    fmt(row["speed"]),
                    row["model"],
                    row["status"],
                    ", ".join(fmt(v) for v in factors if v is not None) or row["message"],
                    ", ".join(fmt(v) for v in ref_factors if v is not None),
                ]
            )
    return Table(
        "The check model at the reference design and at the optimum: dynamic factors of each sheave.",
        ["design", "speed [m/s]", "model", "status", "dynamic factors", "galerkin dynamic factors"],
        rows,
    )
