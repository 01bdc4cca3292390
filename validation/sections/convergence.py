"""Section 5: convergence of each formulation over its resolution."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FormatStrFormatter, NullFormatter

from validation import convergence, metrics, tolerances
from validation.cache import RunSpec
from validation.checks import Check
from validation.compare import common_dynamic
from validation.sections import FigureRef, Section, Table
from validation.sections.context import MODELS, Context
from validation.sections.figures import save

KEY = "convergence"
_TOL = tolerances.CONVERGED_TOLERANCE


def specs(ctx: Context, model: str, parameter: str) -> list[RunSpec]:
    return convergence.study_specs(
        model, parameter, ctx.scenario, convergence.levels(parameter, ctx.quick, ctx.scenario)
    )


def plan(ctx: Context) -> list[RunSpec]:
    return [s for model, parameter in convergence.STUDIES for s in specs(ctx, model, parameter)]


def trends(ctx: Context, model: str, parameter: str) -> list[convergence.Trend] | None:
    """The study's trends, None when a run failed."""
    found = [ctx.dynamic(s) for s in specs(ctx, model, parameter)]
    runs = [r for r in found if r is not None]
    if len(runs) < len(found):
        return None
    h = [
        convergence.resolution(parameter, v, ctx.scenario.rope.span)
        for v in convergence.levels(parameter, ctx.quick, ctx.scenario)
    ]
    return convergence.analyse(h, runs, ctx.scenario.one_rocker)


def build(ctx: Context) -> Section:
    sec = Section(
        KEY,
        "5 Convergence",
        intro=(
            "Each formulation is run at a sequence of resolutions: Galerkin modes, multibody elements (at the default "
            "step) and multibody time step (at the default element count). For each quantity the observed order p is "
            "the least-squares slope of log|q_i - q_i+1| against log h_i (h = L/N for modes and elements, the step for "
            "time); the Richardson estimate extrapolates the two finest levels, q* = q_f + (q_f - q_c)/((h_c/h_f)^p - 1) "
            "(the finest value when p is undefined or outside "
            f"{convergence.ORDER_RANGE[0]:g}..{convergence.ORDER_RANGE[1]:g}: "
            "differences zero, not shrinking, or at the noise floor). Criterion: discretisation must not use up the "
            "agreement budget, so the default setting may be at most "
            f"{100 * tolerances.DISCRETISATION_SHARE:g} % of the cross-formulation tolerance away from converged "
            f"(statics {100 * _TOL['static']:g} %, deflections and rocker angle {100 * _TOL['deflection']:g} %, "
            f"filtered forces {100 * _TOL['filtered force']:g} % of the peak). Two measures are checked: "
            "each scalar (static values, peaks) against its Richardson estimate, and each whole time history of the "
            "default against the finest level in the measure of section 2 (largest difference over the larger peak, "
            "checked window), the finest level standing in for the converged history. Raw contact-force peaks are "
            "shown, not checked."
        ),
    )
    defaults = {m: ctx.dynamic(ctx.dynamic_spec(m)) for m in MODELS}
    rocker = ctx.scenario.one_rocker
    default_q = {m: (convergence.quantities(r, rocker) if r is not None else {}) for m, r in defaults.items()}
    for model, parameter in convergence.STUDIES:
        tr = trends(ctx, model, parameter)
        if tr is None:
            bad = next(s for s in specs(ctx, model, parameter) if ctx.result(s) is None)
            sec.checks.append(ctx.failed(KEY, f"{model} over {parameter}", bad))
            continue
        default_value = _setting(ctx, parameter)
        other = MODELS[1 - MODELS.index(model)]
        rows = []
        for trend in tr:
            mine = default_q[model].get(trend.quantity, (None, math.nan))[1]
            theirs = default_q[other].get(trend.quantity, (None, math.nan))[1]
            if trend.kind in convergence.CONVERGED_TOLERANCE and math.isfinite(mine):
                sec.checks.append(_check(model, parameter, default_value, trend, mine))
            rows.append(
                [trend.quantity]
                + [f"{v:.6g}" for v in trend.values]
                + [
                    f"{trend.order:.2f}" if math.isfinite(trend.order) else "undefined",
                    f"{trend.estimate:.6g}",
                    _pct(trend.distance(mine)),
                    _pct(trend.distance(theirs)),
                ]
            )
        values = convergence.levels(parameter, ctx.quick, ctx.scenario)
        sec.checks += _history_checks(ctx, model, parameter, default_value, values[-1])
        sec.tables.append(
            Table(
                f"{model} over {parameter} (default {default_value:g}): values per level, observed order p, Richardson "
                f"estimate q*, distance of the {model} default and of the {other} default from q*.",
                ["quantity"] + [f"{v:g}" for v in values] + ["p", "q*", f"{model} default", f"{other} default"],
                rows,
            )
        )
        sec.figures.append(_figure(ctx, model, parameter, tr))
        sec.figures.append(_history_figure(ctx, model, parameter, default_value))
    finest = _finest_table(ctx)
    if finest is not None:
        sec.tables.append(finest)
    return sec


def _history_checks(ctx: Context, model: str, parameter: str, default: float, finest: float) -> list[Check]:
    """The default run's time histories against the finest level of the study."""
    base, fine = ctx.dynamic(ctx.dynamic_spec(model)), ctx.dynamic(specs(ctx, model, parameter)[-1])
    span = ctx.scenario.rope.span
    if (
        base is None
        or fine is None
        or convergence.resolution(parameter, default, span) <= convergence.resolution(parameter, finest, span)
    ):
        return []  # a default at or beyond the finest level has nothing finer to be held against
    pair = common_dynamic(base, fine, ctx.scenario.one_rocker)
    return metrics.dynamic_checks(
        KEY,
        pair,
        (f"{model} {parameter}={default:g}", f"{parameter}={finest:g}"),
        ctx.scenario.rope.span,
        label=f"{model} {parameter}={default:g} against {finest:g}",
        tolerance=tolerances.CONVERGED_TOLERANCE,
    )


def _finest_table(ctx: Context) -> Table | None:
    """The two formulations at their finest resolutions, side by side (not checked: information)."""
    (gm, gp), (mm, mp) = convergence.STUDIES[0], convergence.STUDIES[1]
    a, b = ctx.dynamic(specs(ctx, gm, gp)[-1]), ctx.dynamic(specs(ctx, mm, mp)[-1])
    if a is None or b is None:
        return None
    pair = common_dynamic(a, b, ctx.scenario.one_rocker)
    rows = [
        [r["signal"], f"{100 * r['max_diff_rel']:.2f} %"]
        for r in metrics.peak_rows(pair, metrics.checked_window(pair, ctx.scenario.rope.span))
        if r["kind"] != "force"
    ]
    return Table(
        f"The formulations at their finest levels ({gp} = {convergence.levels(gp, ctx.quick, ctx.scenario)[-1]:g} "
        f"against {mp} = {convergence.levels(mp, ctx.quick, ctx.scenario)[-1]:g}): largest difference over the larger "
        "peak in the checked window, for comparison with section 2 (information, not checked).",
        ["signal", "max diff / peak"],
        rows,
    )


def _setting(ctx: Context, parameter: str) -> float:
    table, key = parameter.split(".")
    return getattr(getattr(ctx.scenario, table), key)


def _check(model: str, parameter: str, default: float, trend: convergence.Trend, value: float) -> Check:
    return Check(
        KEY,
        f"{model} {parameter}={default:g}: {trend.quantity}",
        "",
        value,
        trend.estimate,
        trend.distance(value),
        convergence.CONVERGED_TOLERANCE[trend.kind],
        "relative",
        f"default setting against the Richardson estimate over {parameter} = "
        f"{', '.join(f'{v:g}' for v in trend.h)} (as h), observed order " + _order_text(trend.order),
    )


def _order_text(order: float) -> str:
    low, high = convergence.ORDER_RANGE
    if not math.isfinite(order):
        return "undefined (finest value used)"
    return f"{order:.2f}" + ("" if low <= order <= high else f" (outside {low:g}..{high:g}: finest value used)")


def _pct(value: float) -> str:
    return f"{100 * value:.3f} %" if math.isfinite(value) else "n/a"


def _figure(ctx: Context, model: str, parameter: str, trends: list[convergence.Trend]):
    fig = Figure(figsize=(8, 4), layout="constrained")
    ax = fig.subplots()
    cols = {"h": trends[0].h}
    for trend in trends:
        err = np.array([trend.distance(v) for v in trend.values])
        cols[trend.quantity] = trend.values
        shown = err > 0
        if not shown.any():
            continue
        raw = trend.kind == "raw force"
        label = trend.quantity + (f" (p = {trend.order:.2f})" if math.isfinite(trend.order) else " (p undefined)")
        ax.loglog(trend.h[shown], err[shown], marker="o", ms=3, ls=":" if raw else "-", lw=0.9, label=label)
    ax.set_xlabel(f"h of {parameter}" + (" [s]" if parameter == "mbs.step" else " (L/N) [m]"))
    ax.set_ylabel("|q - q*| / |q*|")
    ax.set_title(f"{model}: convergence over {parameter} (dotted: raw contact-force peaks)", fontsize="medium")
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize="x-small")
    return save(
        ctx.fig_dir,
        f"convergence_{parameter.replace('.', '_')}",
        fig,
        cols,
        f"{model}: relative distance of each quantity from its Richardson estimate against the resolution "
        f"h ({parameter}); the CSV holds the values per level.",
    )


def _history_figure(ctx: Context, model: str, parameter: str, default: float) -> FigureRef:
    """Distance of each level's time histories from the finest level (the measure of the history checks)."""
    values = convergence.levels(parameter, ctx.quick, ctx.scenario)
    found = [ctx.dynamic(s) for s in specs(ctx, model, parameter)]
    runs = [r for r in found if r is not None]
    assert len(runs) == len(found), "drawn only after trends() found every run"
    rocker = ctx.scenario.one_rocker
    rows: dict[tuple[str, str], list[float]] = {}
    for run in runs[:-1]:
        pair = common_dynamic(run, runs[-1], rocker)
        for r in metrics.peak_rows(pair, metrics.checked_window(pair, ctx.scenario.rope.span)):
            if r["kind"] != "force":
                rows.setdefault((r["signal"], r["kind"]), []).append(r["max_diff_rel"])
    fig = Figure(figsize=(8, 3.8), layout="constrained")
    ax = fig.subplots()
    x = np.asarray(values[:-1], dtype=float)
    cols = {parameter: x}
    for (name, kind), diffs in rows.items():
        ax.plot(
            x,
            100 * np.asarray(diffs),
            marker="o",
            ms=3,
            lw=0.9,
            ls="--" if kind == "filtered force" else "-",
            label=name,
        )
        cols[name] = np.asarray(diffs)
    for kind, style in (("deflection", "-"), ("filtered force", "--")):
        ax.axhline(100 * _TOL[kind], color="k", ls=style, lw=0.8, alpha=0.6)
    ax.axvline(default, color="grey", ls=":", lw=1)
    ax.set_xscale("log", base=2)
    ax.set_xticks(x, [f"{v:g}" for v in x])
    ax.minorticks_off()
    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(FormatStrFormatter("%g"))
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel(f"{parameter} (dotted: the default {default:g})")
    ax.set_ylabel(f"max diff / peak against {values[-1]:g} [%]")
    ax.set_title(
        f"{model}: time histories against the finest level; black: tolerance of deflections and angle "
        "(solid), filtered forces (dashed)",
        fontsize="small",
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="x-small", ncol=2)
    return save(
        ctx.fig_dir,
        f"convergence_history_{parameter.replace('.', '_')}",
        fig,
        cols,
        f"{model}: largest difference of each checked time history from the finest level "
        f"({parameter} = {values[-1]:g}) over the larger peak, checked window, per level; the value at the "
        "default is the history check of this section.",
    )


def force_notes(ctx: Context) -> dict[str, str]:
    """Per force signal of section 2: how much its peak changes between the two finest levels of each study."""
    notes: dict[str, list[str]] = {}
    for model, parameter in convergence.STUDIES:
        tr = trends(ctx, model, parameter)
        if tr is None:
            continue
        values = convergence.levels(parameter, ctx.quick, ctx.scenario)
        for trend in tr:
            if "peak sheave" not in trend.quantity:
                continue
            signal = trend.quantity.replace("peak ", "").replace(", raw", "").replace(" [N]", "")
            notes.setdefault(signal, []).append(
                f"{model[0].upper()} {values[-2]:g}->{values[-1]:g} {parameter.split('.')[1]}: "
                f"{100 * trend.finest_change:.2f} %"
            )
    return {k: "; ".join(v) for k, v in notes.items()}
