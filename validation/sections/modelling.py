"""Section 7: modelling differences that are not errors, each quantified by a run."""

from __future__ import annotations

import numpy as np

from validation import metrics
from validation.cache import RunSpec
from validation.compare import common_dynamic
from validation.convergence import quantities
from validation.scenario import LOAD_MODELS
from validation.sections import Section, Table
from validation.sections.context import MODELS, Context, variant
from validation.sections.dynamic import spec as dynamic_spec

KEY = "modelling"
#: A near-point contact: a 5 cm sheave, its axle raised so the sheave top stays put.
SMALL_RADIUS = 0.05


def anchor_variant(ctx: Context) -> dict:
    other = "fixed" if ctx.scenario.rope.right_anchor == "counterweight" else "counterweight"
    return {"rope.right_anchor": other}


def contact_variant(ctx: Context) -> dict:
    sup = ctx.scenario.support
    if sup.type == "rocker":
        return {"support.sheave_radius": SMALL_RADIUS, "support.axle_height": sup.axle_height + sup.sheave_radius
                - SMALL_RADIUS}
    return {"support.sheave_radius": SMALL_RADIUS}


def load_variants(ctx: Context) -> list[str]:
    return [load for load in LOAD_MODELS if load not in ("none", ctx.scenario.cabin.load)]


def _spec(ctx: Context, model: str, overrides: dict) -> RunSpec:
    return RunSpec(model, "dynamic", variant(ctx.scenario, **overrides))


def plan(ctx: Context) -> list[RunSpec]:
    specs = [_spec(ctx, "mbs", anchor_variant(ctx))]
    if ctx.scenario.support.type != "none":
        specs += [_spec(ctx, m, contact_variant(ctx)) for m in MODELS]
    if ctx.scenario.cabin.load != "none":
        specs += [_spec(ctx, m, {"cabin.load": load}) for load in load_variants(ctx) for m in MODELS]
    return specs


def build(ctx: Context) -> Section:
    sec = Section(KEY, "7 Modelling differences that are not errors", intro=(
        "The formulations differ on purpose in three places. Each difference is quantified by runs that switch it "
        "off or swap it; the numbers below are effects of modelling choices, not errors, and are not checked "
        "(except that both formulations must agree for every cabin load model, like section 2)."))
    base = {m: ctx.result(dynamic_spec(ctx, m)) for m in MODELS}
    if any(r is None for r in base.values()):
        return sec
    rocker = ctx.scenario.support.type == "rocker"
    _anchor(ctx, sec, base, rocker)
    if ctx.scenario.support.type != "none":
        _contact(ctx, sec, base, rocker)
    if ctx.scenario.cabin.load != "none":
        _loads(ctx, sec, base, rocker)
    return sec


def _row(label: str, r, rocker: bool) -> list[str]:
    q = quantities(r, rocker)
    keys = ["static max |w| [m]", "peak |w| under cabin [m]"] + (["peak |rocker angle| [rad]"] if rocker else [])
    keys += [k for k in q if k.endswith("filtered [N]")]
    return [label] + [f"{q[k][1]:.5g}" for k in keys]


def _header(r, rocker: bool) -> list[str]:
    q = quantities(r, rocker)
    keys = ["static max |w| [m]", "peak |w| under cabin [m]"] + (["peak |rocker angle| [rad]"] if rocker else [])
    return ["run"] + keys + [k for k in q if k.endswith("filtered [N]")]


def _change(q: dict, ref: dict, name: str) -> float:
    """Relative change of quantity ``name`` against ``ref``, %."""
    return 100 * (q[name][1] / ref[name][1] - 1) if ref[name][1] else float("nan")


def _anchor(ctx: Context, sec: Section, base: dict, rocker: bool) -> None:
    spec = _spec(ctx, "mbs", anchor_variant(ctx))
    other = ctx.result(spec)
    anchor = ctx.scenario.rope.right_anchor
    rows = [_row(f"galerkin (constant tension S)", base["galerkin"], rocker),
            _row(f"mbs, right anchor {anchor} (scenario)", base["mbs"], rocker)]
    if other is None:
        sec.warnings.append(f"run failed: {spec.label}: {ctx.error(spec)}")
    else:
        rows.append(_row(f"mbs, right anchor {anchor_variant(ctx)['rope.right_anchor']}", other, rocker))
        tension = {k: v for k, v in other.extra.items() if "tension" in k}
        qa, qb = quantities(base["mbs"], rocker), quantities(other, rocker)
        change = _change(qb, qa, "peak |w| under cabin [m]")
        sec.notes += (f"**Anchor:** switching the multibody rope's right anchor from {anchor} to "
                      f"{anchor_variant(ctx)['rope.right_anchor']} changes its peak deflection under the cabin by "
                      f"{change:+.2f} %. ")
        for name, values in tension.items():
            sec.notes += (f"With the {anchor_variant(ctx)['rope.right_anchor']} anchor, `{name}` ranges over "
                          f"{np.min(values):.0f} .. {np.max(values):.0f} N (scenario tension "
                          f"{ctx.scenario.rope.tension:.0f} N). ")
        sec.notes += "\n\n"
    sec.tables.append(Table(
        "Constant tension against an elastic rope: the Galerkin string keeps S constant; the multibody rope is "
        "elastic (EA), and with a fixed anchor the cabin's load raises its tension, so it deflects less.",
        _header(base["mbs"], rocker), rows))


def _contact(ctx: Context, sec: Section, base: dict, rocker: bool) -> None:
    small = {m: ctx.result(_spec(ctx, m, contact_variant(ctx))) for m in MODELS}
    rows = [_row(f"{m}, R = {ctx.scenario.support.sheave_radius:g} m (scenario)", base[m], rocker) for m in MODELS]
    rows += [_row(f"{m}, R = {SMALL_RADIUS:g} m", r, rocker) for m, r in small.items() if r is not None]
    gaps = []
    for label, pair in (("scenario radius", base), (f"R = {SMALL_RADIUS:g} m", small)):
        if all(r is not None for r in pair.values()):
            p = common_dynamic(pair["galerkin"], pair["mbs"], rocker)
            worst = max((r for r in metrics.peak_rows(p, metrics.checked_window(p, ctx.scenario.rope.span))
                         if r["kind"] != "force"), key=lambda r: r["max_diff_rel"])
            gaps.append(f"{label}: largest galerkin-mbs difference {100 * worst['max_diff_rel']:.2f} % of the peak "
                        f"({worst['signal']})")
    points = np.asarray(base["mbs"].static.sheave_points) - np.asarray(base["galerkin"].static.sheave_points)
    sec.notes += ("**Contact:** point contact (Galerkin: the force acts at the sheave top) against circle contact "
                  "(multibody: the "
                  "rope wraps the circle; the contact point moves with the rope's slope). Static contact points, mbs "
                  "minus galerkin: " + ", ".join(f"sheave {i + 1} dx = {dx * 1e3:.1f} mm, dy = {dy * 1e3:.1f} mm"
                                                 for i, (dx, dy) in enumerate(points.reshape(-1, 2)))
                  + ". Shrinking the sheave to a near point (top height kept) isolates the effect: "
                  + "; ".join(gaps) + ".\n\n")
    sec.tables.append(Table("Point against circle contact: both formulations at the scenario's sheave radius and at "
                            f"R = {SMALL_RADIUS:g} m.", _header(base["mbs"], rocker), rows))


def _loads(ctx: Context, sec: Section, base: dict, rocker: bool) -> None:
    rows = [_row(f"{m}, {ctx.scenario.cabin.load} (scenario)", base[m], rocker) for m in MODELS]
    effects = []
    for load in load_variants(ctx):
        runs = {m: ctx.result(_spec(ctx, m, {"cabin.load": load})) for m in MODELS}
        for m, r in runs.items():
            if r is None:
                sec.checks.append(ctx.failed(KEY, f"cabin load {load}", _spec(ctx, m, {"cabin.load": load})))
            else:
                rows.append(_row(f"{m}, {load}", r, rocker))
                change = _change(quantities(r, rocker), quantities(base[m], rocker), "peak |w| under cabin [m]")
                effects.append(f"{m} {load}: {change:+.2f} %")
        if all(r is not None for r in runs.values()):
            pair = common_dynamic(runs["galerkin"], runs["mbs"], rocker)
            sec.checks += metrics.dynamic_checks(KEY, pair, MODELS, ctx.scenario.rope.span,
                                                 label=f"cabin load {load}")
    if effects:
        sec.notes += (f"**Cabin load model:** peak deflection under the cabin against the scenario's "
                      f"{ctx.scenario.cabin.load} model: " + "; ".join(effects) + ".\n\n")
    sec.tables.append(Table("The cabin's load model: a moving weight (force), an inertial mass on the rope (mass), "
                            "a mass on the suspension spring (oscillator).", _header(base["mbs"], rocker), rows))
