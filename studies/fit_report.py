"""The fit's section: parameters with their confidence intervals, measured and fitted signals overlaid."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from studies import design, figures
from studies.spec import Study
from studies.task import simulate
from validation.report import fmt
from validation.sections import Section, Table


def section(stage: Path, study: Study, outcome: Any) -> Section:
    """Section 2 of a fit report (the fitted model is run once more here for the overlay)."""
    rows = [
        [k, fmt(a), fmt(b), f"± {fmt(c)}", f"[{fmt(b - c)}, {fmt(b + c)}]"]
        for k, a, b, c in zip(outcome.keys, outcome.initial, outcome.fitted, outcome.half_width)
    ]
    table = Table(
        "Fitted parameters with 95 % confidence intervals from the Jacobian at the optimum "
        "(s^2 (J^T J)^-1, Student t).",
        ["parameter", "initial", "fitted", "95 % half-width", "interval"],
        rows,
    )
    intro = (
        f"scipy.optimize.least_squares on {', '.join(outcome.measured['signals'])} (each scaled by its "
        f"measured standard deviation), {outcome.evaluations} residual evaluations; optimiser: "
        f"{outcome.message}; final cost {fmt(outcome.cost)}."
    )
    return Section("fit", "2 Fit", intro, figures=[_overlay(stage, study, outcome)], tables=[table])


def _overlay(stage: Path, study: Study, outcome: Any):
    scenario = design.resolve(study, dict(zip(outcome.keys, map(float, outcome.fitted))))
    result = simulate(study.models[0], scenario)
    columns = result.columns(with_rocker=scenario.one_rocker)
    names = list(outcome.measured["signals"])
    t = np.asarray(outcome.measured["t"])
    fig = Figure(figsize=(8, 2.4 * len(names)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(names), 1, sharex=True))
    data: dict[str, np.ndarray] = {"t": t}
    for ax, name in zip(axes, names):
        measured = np.asarray(outcome.measured["signals"][name])
        fitted = np.interp(t, result.t, columns[name])
        data[f"measured.{name}"], data[f"fitted.{name}"] = measured, fitted
        ax.plot(t, measured, ".", ms=2, color="0.4", label="measured")
        ax.plot(t, fitted, color="tab:red", lw=1.0, label="fitted model")
        ax.set_ylabel(name, fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="x-small")
    axes[-1].set_xlabel("t [s]")
    return figures.save(
        stage,
        "fit",
        fig,
        data,
        "Measured signals (points) and the model at the fitted parameters (line) on the measured time grid.",
    )
