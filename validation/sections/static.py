"""Section 1: static equilibrium, cabin at its position and along the span."""

from __future__ import annotations

import dataclasses

import numpy as np
from matplotlib.figure import Figure

from ropeway_spec.results import StaticResult
from validation import drawing, metrics
from validation.cache import RunSpec
from validation.compare import common_static
from validation.sections import FigureRef, Section, Table
from validation.sections.context import MODELS, Context
from validation.sections.figures import COLORS, overlay, save

KEY = "static"
#: Cabin positions of the static sweep as fractions of the span (the
#: scenario's own position comes first); chosen off the usual sheave places.
SWEEP = (0.1, 0.25, 0.4, 0.55, 0.7, 0.9)


def positions(ctx: Context) -> list[float]:
    """Cabin positions of the static comparison, m (several cabins: the first's, at the scenario's places only)."""
    s = ctx.scenario
    first = s.cabins[0].position
    if not s.has_cabin or len(s.cabins) > 1:
        return [first]
    sweep = [round(f * s.rope.span, 6) for f in (SWEEP[::2] if ctx.quick else SWEEP)]
    return [first] + [p for p in sweep if abs(p - first) > 1e-9]


def at(ctx: Context, position: float):
    """The scenario with the cabin at ``position`` (several cabins: the scenario itself, its own places)."""
    if len(ctx.scenario.cabins) > 1:
        return ctx.scenario
    return ctx.scenario.with_values(**{"cabin.position": position})


def spec(ctx: Context, model: str, position: float) -> RunSpec:
    """The static run of one model with the cabin at ``position``."""
    return RunSpec(model, "static", at(ctx, position))


def plan(ctx: Context) -> list[RunSpec]:
    return [spec(ctx, m, p) for p in positions(ctx) for m in MODELS]


def build(ctx: Context) -> Section:
    sec = Section(
        KEY,
        "1 Static equilibrium",
        intro=(
            "Static equilibrium of both formulations with the cabin at the scenario's position and at "
            f"{len(positions(ctx)) - 1} more positions along the span (cabin as a point weight m g; the oscillator "
            "spring carries the same weight statically). Deflection lines are compared on the union of both x "
            "grids; sheave forces relative to each sheave's own load, rocker and beam angles relative to the "
            "largest angle of the sweep. The multibody cable is a rope over frictionless rollers: its tension keeps "
            "its magnitude through every roller and cabin, so its horizontal tension steps by F t there (F the "
            "force, t the rope's slope) where the issues' string keeps S (galerkin.horizontal_tension = \"stepped\" "
            "steps the string's at the rollers alone), and it reports each roller's force along the rope's normal. "
            "Its forces and angles are compared less that difference, computed exactly from the "
            "two string polygons on the same towers (the table of modelling differences); the raw values are in "
            "the table of static results."
        ),
    )
    rocker = ctx.scenario.one_rocker
    pairs: dict[float, tuple[StaticResult, StaticResult]] = {}
    for p in positions(ctx):
        a, b = (ctx.static(spec(ctx, m, p)) for m in MODELS)
        if a is None or b is None:
            bad = spec(ctx, MODELS[0] if a is None else MODELS[1], p)
            sec.checks.append(ctx.failed(KEY, f"static, cabin at {p:g} m", bad))
            continue
        pairs[p] = (a, b)
    if not pairs:
        return sec
    scale = max(float(np.max(np.abs(r.beam_angles), initial=abs(r.rocker_angle))) for pr in pairs.values() for r in pr)
    beams = not rocker and ctx.scenario.beam_count > 0
    gaps = {p: _gap(ctx, p, a, b) for p, (a, b) in pairs.items()}  # an exact solve each: once per position
    for p, (a, b) in pairs.items():
        label = _label(ctx, p)
        sec.checks += metrics.static_checks(
            KEY, label, a, b, rocker_scale=scale, with_rocker=rocker, gap=gaps[p], with_beams=beams
        )
        if rocker:
            sec.checks += [metrics.rocker_moment_check(KEY, label, at(ctx, p), r) for r in (a, b)]
    first = next(iter(pairs))
    sec.figures.append(_drawing(ctx, pairs[first][0]))
    pair = common_static(*pairs[first])
    fig = overlay(
        pair.x,
        {m: w for m, w in zip(MODELS, (pair.w_a, pair.w_b))},
        "w [m]",
        f"Static deflection, {_label(ctx, first)}",
        xlabel="x [m]",
    )
    sec.figures.append(
        save(
            ctx.fig_dir,
            "static_line",
            fig,
            {"x": pair.x, "w_galerkin": pair.w_a, "w_mbs": pair.w_b},
            f"Static deflection lines, {_label(ctx, first)}; difference below.",
        )
    )
    if len(pairs) > 1:
        sec.figures.append(_sweep_lines(ctx, pairs))
        sec.figures.append(_sweep_scalars(ctx, pairs, rocker))
    sec.tables.append(_table(ctx, pairs, rocker))
    if any(g is not None for g in gaps.values()):
        sec.tables.append(_gap_table(gaps))
    return sec


def _gap_table(gaps: dict[float, metrics.StaticGap | None]) -> Table:
    """The exact modelling difference (multibody less Galerkin) per cabin position, sheave and beam."""
    first = next(g for g in gaps.values() if g is not None)
    header = ["cabin x [m]"] + [f"dF{i + 1} [N]" for i in range(len(first.forces))]
    header += [f"dphi{j + 1} [mrad]" for j in range(len(first.angles))]
    rows = [
        [f"{p:g}"] + [f"{f:.1f}" for f in g.forces] + [f"{1e3 * a:.4f}" for a in g.angles]
        for p, g in gaps.items()
        if g is not None
    ]
    return Table(
        "Exact modelling difference, multibody less Galerkin (the frictionless rope's polygon less the constant-S "
        "string's): subtracted from the multibody values in the checks.",
        header,
        rows,
    )


def _gap(ctx: Context, p: float, a: StaticResult, b: StaticResult) -> metrics.StaticGap | None:
    """The exact modelling difference of the multibody cable (b) from the Galerkin string (a) at ``p``: the
    frictionless rope's stepped horizontal tension and normal forces, which the issues' constant-S string
    leaves out (metrics.StaticGap); None for another pair of models or without an exact tower solution."""
    if (a.model, b.model) != ("galerkin", "mbs"):
        return None
    return metrics.static_model_gap(at(ctx, p))


def _drawing(ctx: Context, rest: StaticResult) -> FigureRef:
    """The scenario drawn from the first formulation's equilibrium (a key figure of the first page)."""
    columns = {"x": rest.x, f"w_{rest.model}": rest.w}
    ref = save(ctx.fig_dir, "scenario", drawing.draw(ctx.scenario, rest), columns, _DRAWING)
    return dataclasses.replace(ref, key=True)


_DRAWING = (
    "The scenario: the rope at rest with the cabin at its start (vertical scale exaggerated), and the tower to "
    "true scale with its beams at their static angles and the rollers numbered as in every table "
    "(from the first formulation's static equilibrium)."
)


def _label(ctx: Context, p: float) -> str:
    s = ctx.scenario
    if len(s.cabins) > 1:
        return "cabins at " + ", ".join(f"{c.position:g}" for c in s.cabins) + " m"
    return "no cabin" if not s.has_cabin else f"cabin at {p:g} m"


def _sweep_lines(ctx: Context, pairs: dict[float, tuple[StaticResult, StaticResult]]) -> FigureRef:
    fig = Figure(figsize=(8, 4.6), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=[3, 1.3])
    cols: dict[str, np.ndarray] = {}
    x = np.linspace(0.0, ctx.scenario.rope.span, 1001)
    cols["x"] = x
    for p, (a, b) in pairs.items():
        pair = common_static(a, b)
        wa, wb = np.interp(x, pair.x, pair.w_a), np.interp(x, pair.x, pair.w_b)
        (line,) = top.plot(x, wa, lw=1.1, label=f"{p:g} m")
        top.plot(x, wb, lw=1.1, ls="--", color=line.get_color())
        bottom.plot(pair.x, pair.w_a - pair.w_b, lw=0.8, color=line.get_color())
        cols[f"w_galerkin_cabin_{p:g}"], cols[f"w_mbs_cabin_{p:g}"] = wa, wb
    top.set_ylabel("w [m]")
    top.set_title("Static deflection for each cabin position (galerkin solid, mbs dashed)", fontsize="medium")
    top.legend(fontsize="x-small", ncol=4, title="cabin at", title_fontsize="x-small")
    bottom.set_ylabel("galerkin - mbs [m]", fontsize="small")
    bottom.set_xlabel("x [m]")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    return save(
        ctx.fig_dir,
        "static_sweep_lines",
        fig,
        cols,
        "Static deflection lines for every cabin position, both formulations; differences below.",
    )


def _sweep_scalars(ctx: Context, pairs: dict[float, tuple[StaticResult, StaticResult]], rocker: bool) -> FigureRef:
    ps = np.array(list(pairs))
    order = np.argsort(ps)
    nsheaves = len(next(iter(pairs.values()))[0].sheave_forces)
    rows = 1 + (1 if rocker else 0) + (1 if nsheaves else 0)
    fig = Figure(figsize=(8, 2.3 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, 1, sharex=True))
    cols = {"cabin_x": ps[order]}
    for k, m in enumerate(MODELS):
        res = [pairs[p][k] for p in ps[order]]
        style = dict(color=COLORS[m], marker="o" if k == 0 else "x", ls="-" if k == 0 else "--", label=m)
        sag = np.array([r.max_sag for r in res])
        axes[0].plot(ps[order], sag, **style)
        cols[f"max_sag_{m}"] = sag
        if rocker:
            phi = np.array([r.rocker_angle for r in res])
            axes[1].plot(ps[order], np.degrees(phi), **style)
            cols[f"rocker_angle_{m}"] = phi
        for i in range(nsheaves):
            f = np.array([r.sheave_forces[i] for r in res])
            axes[-1].plot(
                ps[order], f / 1e3, **(style | {"label": f"{m} sheave {i + 1}"}), alpha=1.0 if i == 0 else 0.6
            )
            cols[f"sheave{i + 1}_force_{m}"] = f
    axes[0].set_ylabel("max sag [m]")
    if rocker:
        axes[1].set_ylabel("rocker angle [deg]")
    if nsheaves:
        axes[-1].set_ylabel("sheave force [kN]")
    axes[-1].set_xlabel("cabin position [m]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small", ncol=2)
    return save(
        ctx.fig_dir,
        "static_sweep_scalars",
        fig,
        cols,
        "Max sag, rocker angle and sheave forces against the cabin position, both formulations.",
    )


def _table(ctx: Context, pairs: dict[float, tuple[StaticResult, StaticResult]], rocker: bool) -> Table:
    nsheaves = len(next(iter(pairs.values()))[0].sheave_forces)
    header = ["cabin x [m]", "max sag G [m]", "max sag M [m]"]
    header += ["phi G [mrad]", "phi M [mrad]"] if rocker else []
    header += [f"F{i + 1} {m[0].upper()} [N]" for i in range(nsheaves) for m in MODELS]
    rows = []
    for p, (a, b) in pairs.items():
        row = [f"{p:g}", f"{a.max_sag:.5f}", f"{b.max_sag:.5f}"]
        row += [f"{a.rocker_angle * 1e3:.4f}", f"{b.rocker_angle * 1e3:.4f}"] if rocker else []
        row += [f"{r.sheave_forces[i]:.1f}" for i in range(nsheaves) for r in (a, b)]
        rows.append(row)
    return Table("Static results per cabin position (G = galerkin, M = mbs).", header, rows)
