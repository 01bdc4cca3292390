"""Section 3: lift-off, every interval where a sheave carries no load."""

from __future__ import annotations

from typing import Any, cast

import numpy as np
from matplotlib.figure import Figure

from ropeway_spec.results import LIFTOFF_FORCE, DynamicResult
from ropeway_spec.scenario import Scenario, load_scenario
from validation import metrics, tolerances
from validation.cache import RunSpec
from validation.sections import FigureRef, Section, Table
from validation.sections.context import MODELS, Context
from validation.sections.figures import COLORS, save

KEY = "liftoff"
#: Built-in scenario whose second sheave is lifted off by design.
DEMO = "liftoff"


def demo_spec(ctx: Context, model: str) -> RunSpec:
    """The dynamic run of the built-in lift-off scenario."""
    return RunSpec(model, "dynamic", ctx.settle(load_scenario(DEMO)))


def plan(ctx: Context) -> list[RunSpec]:
    if not ctx.scenario.has_support:
        return []
    return [demo_spec(ctx, m) for m in MODELS]


def build(ctx: Context) -> Section:
    sec = Section(
        KEY,
        "3 Lift-off",
        intro=(
            f"A sheave is lifted off while its contact force is below {LIFTOFF_FORCE:g} N (penalty contact gives "
            "exactly zero when the rope is clear). Intervals are bounded by the output samples around the unloaded "
            "stretch."
        ),
    )
    if not ctx.scenario.has_support:
        sec.intro += " The scenario has no support, so there is nothing to lift off."
        return sec
    runs = {m: ctx.dynamic(ctx.dynamic_spec(m)) for m in MODELS}
    finished = {m: r for m, r in runs.items() if r is not None}
    if len(finished) == len(runs):
        _report_runs(ctx, sec, finished, "scenario", ctx.scenario)
    found = {m: ctx.dynamic(demo_spec(ctx, m)) for m in MODELS}
    demo = {m: r for m, r in found.items() if r is not None}
    if len(demo) < len(found):
        sec.checks += [ctx.failed(KEY, "lift-off scenario", demo_spec(ctx, m)) for m in MODELS if found[m] is None]
        return sec
    sec.intro += (
        f"\n\n**Detector check on the built-in `{DEMO}` scenario:** its second sheave is 0.3 m below "
        "the anchor line, so the rope rests on it only while the 800 kg weight is near (about 46 m to "
        "87 m). Both formulations must find the same first take-up of load and final lift-off; short "
        "bounces in between are listed. These are expected lift-offs, not warnings about the validated "
        "scenario."
    )
    sec.checks += metrics.liftoff_agreement(KEY, demo["galerkin"], demo["mbs"])
    _report_runs(ctx, sec, demo, "demo", load_scenario(DEMO), warn=False)
    return sec


def _report_runs(
    ctx: Context, sec: Section, runs: dict[str, DynamicResult], slug: str, scenario: Scenario, warn: bool = True
) -> None:
    """The lift-off table, warnings naming each lifted sheave (its tower and roller among several towers) and the
    times, and the figure of ``runs`` of ``scenario``."""
    rows: list[list[str]] = []
    name = scenario.name
    for m, r in runs.items():
        lifted = metrics.static_liftoff(r.static)
        for row in metrics.liftoff_summary(r):
            spans = ", ".join(f"{a:.3f}-{b:.3f} s" for a, b in row["intervals"]) or "none"
            rows.append(
                [
                    m,
                    str(row["sheave"]),
                    spans,
                    f"{row['min_force']:.1f}",
                    f"{row['t_min']:.3f}",
                    " / ".join(f"{x:.2f}" for x in row["cabins_x_min"]),
                    "yes" if row["sheave"] in lifted else "no",
                ]
            )
            if warn and (row["intervals"] or row["sheave"] in lifted):
                edge = r.map_x[-1] - tolerances.ANCHOR_EXCLUSION_M
                near = [a for a, _ in row["intervals"] if max(_cabins_at(r, a)) > edge]
                where = (
                    f" (all with a cabin in the last {tolerances.ANCHOR_EXCLUSION_M:g} m before the anchor)"
                    if row["intervals"] and len(near) == len(row["intervals"])
                    else ""
                )
                sec.warnings.append(
                    f"LIFT-OFF ({name}, {m}): {metrics.sheave_label(scenario, row['sheave'])} carries no load "
                    f"during {spans}"
                    + (" and in the static equilibrium" if row["sheave"] in lifted else "")
                    + f"{where}; smallest load {row['min_force']:.1f} N at t = {row['t_min']:.3f} s, "
                    + _cabins_words(row["cabins_x_min"])
                    + "."
                )
    sec.tables.append(
        Table(
            f"Lift-off intervals and smallest sheave load, scenario `{name}`.",
            [
                "model",
                "sheave",
                "lift-off intervals",
                "min load [N]",
                "at t [s]",
                _cabin_header(scenario),
                "lifted in static",
            ],
            rows,
        )
    )
    sec.figures.append(_figure(ctx, runs, slug, name))


def _cabins_at(r: DynamicResult, t: float) -> list[float]:
    """Every cabin's x at time t (s), m."""
    xs = r.cabins[:, :, 0].T if r.cabin_count > 1 else [r.cabin_x]
    return [float(np.interp(t, r.t, x)) for x in xs]


def _cabins_words(xs: list[float]) -> str:
    """ "cabin at 52.30 m", or with several "cabins at 250.30 / 130.30 / 10.30 m"."""
    if len(xs) == 1:
        return f"cabin at {xs[0]:.2f} m"
    return "cabins at " + " / ".join(f"{x:.2f}" for x in xs) + " m"


def _cabin_header(scenario: Scenario) -> str:
    """The table's cabin column: one position, or every cabin's in cabin order."""
    return "cabin x [m]" if len(scenario.cabins) == 1 else "cabins x [m] (1 / 2 / ...)"


def _figure(ctx: Context, runs: dict[str, DynamicResult], slug: str, name: str) -> FigureRef:
    r0 = next(iter(runs.values()))
    n = r0.sheave_forces.shape[1]
    fig = Figure(figsize=(8, 2.2 * n), layout="constrained")
    # matplotlib's stub types subplots(n, 1) as Axes; for n > 1 it is an array of them
    axes = np.atleast_1d(cast(Any, fig.subplots(n, 1, sharex=True)))
    cols = {"t": r0.t, "cabin_x": r0.cabin_x}
    for i, ax in enumerate(axes):
        for k, (m, r) in enumerate(runs.items()):
            ax.plot(r.t, r.sheave_forces[:, i] / 1e3, color=COLORS[m], lw=0.9, ls="-" if k == 0 else "--", label=m)
            for a, b in metrics.liftoff_summary(r)[i]["intervals"]:
                ax.axvspan(a, max(b, a + 0.5 * (r.t[1] - r.t[0])), color=COLORS[m], alpha=0.15)
            cols[f"sheave{i + 1}_force_{m}"] = r.sheave_forces[:, i]
        ax.set_ylabel(f"sheave {i + 1} [kN]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small")
    axes[0].set_title(f"Sheave contact forces, `{name}`; shaded: lift-off intervals", fontsize="medium")
    axes[-1].set_xlabel("t [s]")
    return save(
        ctx.fig_dir,
        f"liftoff_{slug}",
        fig,
        cols,
        f"Sheave forces of both formulations in `{name}`, lift-off intervals shaded per formulation.",
    )
