"""``ropeway cableway``: run the cable-way cabin and write files; the pieces of its studies.

A run writes ``timeseries.csv`` (t, s, u, beta_deg, excursion on the output
grid) and ``summary.json`` (extremes, resolved parameters and their hash,
solver settings, wall time, provenance), atomically: a failing run leaves
nothing behind. A study (``--study NAME``) runs through the studies engine
(studies.cableway_study) and writes with the functions here: one CSV per
case, ``<study>.png`` (three stacked panels, one line per case, or per pair
the difference of the pair) and a ``summary.json``. :func:`run_study` runs a
study's cases in this process, for the validation report's section.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from cableway.params import Cableway, Study, load_cableway
from cableway.result import CablewayResult
from ropeway_spec.console import captured_stdout
from ropeway_spec.family import family
from ropeway_spec.tomlio import fail_if
from validation.outputs import check_out, staged_output, write_csv, write_json
from validation.provenance import provenance
from validation.signals import peak

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: The plotted outputs: result field, axis label.
PANELS = (("excursion", "s - s_d [m]"), ("u", "u [m]"), ("beta_deg", "beta [deg]"))


def solve(cableway: Cableway, model: str) -> CablewayResult:
    """One run of a model family ("ode" or "mbs"), the solver's console output captured."""
    module = family(f"cableway-{model}").load()
    with captured_stdout():
        result: CablewayResult = module.simulate(cableway)
    return result


def run_study(plan: Study, model: str) -> list[CablewayResult]:
    """Every case of a study, in order, in this process (the report section's few short cases)."""
    return [solve(case.cableway, model) for case in plan.cases]


def extremes(result: CablewayResult) -> dict[str, dict[str, float]]:
    """Largest and smallest value of each output with its time."""
    return {name: peak(result.t, values) for name, values in result.columns().items() if name != "t"}


def run_summary(cableway: Cableway, result: CablewayResult, command: str) -> dict[str, Any]:
    """The summary.json content of one run."""
    return {
        "model": result.model,
        "command": command,
        "parameters_hash": cableway.hash(),
        "parameters": cableway.to_dict(),
        "extremes": extremes(result),
        "solver": result.solver,
        "wall_time_s": result.wall_time_s,
        **provenance(),
    }


def study_summary(plan: Study, results: list[CablewayResult], model: str, command: str) -> dict[str, Any]:
    """The summary.json content of a study: every case's parameters and extremes."""
    cases = [
        {
            "label": case.label,
            "csv": f"{case.stem}.csv",
            "parameters_hash": case.cableway.hash(),
            "parameters": case.cableway.to_dict(),
            "extremes": extremes(result),
            "solver": result.solver,
            "wall_time_s": result.wall_time_s,
        }
        for case, result in zip(plan.cases, results)
    ]
    pairs = [
        {"label": label, "max_abs_difference": pair_differences(results[i], results[j])} for i, j, label in plan.pairs
    ]
    return {
        "study": plan.name,
        "title": plan.title,
        "model": model,
        "command": command,
        "cases": cases,
        "pairs": pairs,
        **provenance(),
    }


def pair_differences(a: CablewayResult, b: CablewayResult) -> dict[str, float]:
    """max |a - b| of s, u and beta on the common output grid (m, m, deg)."""
    if a.t.shape != b.t.shape or not np.array_equal(a.t, b.t):
        raise ValueError("the two results are not on the same time grid")
    return {
        "s": float(np.max(np.abs(a.s - b.s))),
        "u": float(np.max(np.abs(a.u - b.u))),
        "beta_deg": float(np.max(np.abs(a.beta_deg - b.beta_deg))),
    }


Series = tuple[str, np.ndarray, dict[str, np.ndarray]]
"""One plotted line: label, time [s], values per output field."""


def series(label: str, result: CablewayResult, minus: CablewayResult | None = None) -> Series:
    """A result as a plotted line, or its difference to ``minus`` (same grid)."""
    values = {
        field: getattr(result, field) - (getattr(minus, field) if minus is not None else 0.0) for field, _ in PANELS
    }
    return label, result.t, values


def plot_series(lines: list[Series], title: str, difference: bool = False) -> Figure:
    """Three stacked panels (excursion, u, beta), one line per series."""
    from matplotlib.figure import Figure  # only when a study is plotted: refusing bad input stays quick

    fig = Figure(figsize=(8, 7.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for (field, label), ax in zip(PANELS, axes):
        for name, t, values in lines:
            ax.plot(t, values[field], lw=1.0, label=name)
        ax.set_ylabel(("difference " if difference else "") + label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title)
    return fig


def plot_study(plan: Study, results: list[CablewayResult]) -> Figure:
    """The study's figure: one line per case, or per pair the difference of the pair."""
    if plan.pairs:
        lines = [series(label, results[i], results[j]) for i, j, label in plan.pairs]
        return plot_series(lines, plan.title, difference=True)
    return plot_series([series(case.label, r) for case, r in zip(plan.cases, results)], plan.title)


def default_out(model: str, study_name: str | None) -> Path:
    """results/cableway-<model> for a run, results/cableway-study-<name> for a study."""
    return Path("results") / (f"cableway-study-{study_name}" if study_name else f"cableway-{model}")


def check_sizes(cases: list[Cableway], model: str, allow_large: bool) -> None:
    """Raise a one-line ScenarioError when a case is above the size limits (ropeway_spec.limits)."""
    entry = family(f"cableway-{model}")
    for case in cases:
        fail_if(entry.run_problems(case, "dynamic", allow_large), "cableway")


def run_cableway(args: argparse.Namespace, command_line: str) -> int:
    """Run the model given by the parsed arguments and write its files.

    The parameters (``args.file``, a TOML file with a ``[cableway]`` table,
    and ``--set``), the sizes and the output folder are checked before any solving.
    """
    cableway = load_cableway(args.file, args.overrides)
    out = args.out or default_out(args.model, None)
    check_sizes([cableway], args.model, args.allow_large)
    check_out(out)
    result = solve(cableway, args.model)
    with staged_output(out) as stage:
        write_csv(stage / "timeseries.csv", result.columns())
        write_json(stage / "summary.json", run_summary(cableway, result, command_line))
    big = extremes(result)
    print(
        f"cableway {args.model}: -> {out} (|s - s_d| <= {max(-big['excursion']['min'], big['excursion']['max']):.4f} m, "
        f"beta in [{big['beta_deg']['min']:.2f}, {big['beta_deg']['max']:.2f}] deg, "
        f"wall time {result.wall_time_s:.3f} s)"
    )
    return 0
