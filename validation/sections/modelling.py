"""Section 7: modelling differences that are not errors, each quantified by a run.

A modelling difference is stated with both values and the difference, in
words and in a table; it is not an error and is not checked. Only real
consistency checks are gated: both formulations must agree for every cabin
load model, at a resolution where that load model is converged. For the
moving force and the oscillator that is the scenario's own. The inertial mass
rides on the Galerkin series' residual tail (galerkin.cabin: on the reference
scenario 128 modes agree with 512 within 0.05 % in the deflection under it and
0.8 % in the filtered sheave forces). The multibody mass hangs from its
carriage on the point compliance its cubic elements miss (mbs.kink_compliance,
the default): it is converged at the scenario's elements, and its gate is the
variant's own pair of runs (on the reference, filtered sheave-2 force against
Galerkin of the peak: 1.4 % at 200 elements). With mbs.kink_compliance = false
the mass rides the elements' centre line and its filtered sheave forces
converge only with the element length (6.0 % at 200 elements, 4.9 % at 300,
3.9 % at 400): its gate then runs the multibody model at MASS_ELEMENT_FACTOR
times the scenario's elements, both runs ending ANCHOR_MARGIN before the right
anchor, where that finer rope's Newton iteration failed as the mass reached
the anchor. The checked window ends 5 m before it anyway.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ropeway_spec.results import DynamicResult
from ropeway_spec.scenario import LOAD_MODELS
from validation import metrics
from validation.cache import RunSpec
from validation.compare import common_dynamic
from validation.convergence import level_values, quantities
from validation.sections import Section, Table
from validation.sections.context import MODELS, Context
from validation.sections.figures import save

KEY = "modelling"
#: A near-point contact: a 5 cm sheave, its axle raised so the sheave top stays put.
SMALL_RADIUS = 0.05
#: The quantities of the tables and the figure (name in convergence.quantities).
SHOWN = (
    "static max |w| [m]",
    "peak |w| under cabin [m]",
    "peak |rocker angle| [rad]",
    "peak sheave 1 force, filtered [N]",
    "peak sheave 2 force, filtered [N]",
)
#: The inertial mass's cross-model gate: the multibody elements times this (see the module's docstring).
MASS_ELEMENT_FACTOR = 2
#: ... and both runs end when the mass is this far from the right anchor, m.
ANCHOR_MARGIN = 3.0


def anchor_variant(ctx: Context) -> dict:
    other = "fixed" if ctx.scenario.rope.right_anchor == "counterweight" else "counterweight"
    return {"rope.right_anchor": other}


def contact_variant(ctx: Context) -> dict:
    """Every tower's sheaves at SMALL_RADIUS, a rocker's axles raised to keep its contact points."""
    out: dict = {}
    for i, sup in enumerate(ctx.scenario.towers):
        key = ctx.scenario.tower_key(i)
        out[f"{key}.sheave_radius"] = SMALL_RADIUS
        if sup.type == "rocker":
            assert sup.axle_height is not None, "a rocker has an axle height"
            out[f"{key}.axle_height"] = sup.axle_height + sup.sheave_radius - SMALL_RADIUS
    return out


def load_variants(ctx: Context) -> list[str]:
    # the rope's own loads; the carriage is a vehicle with its own scenario and checks
    own = set(ctx.scenario.cabin_loads)
    return [load for load in LOAD_MODELS if load not in ("none", "carriage") and {load} != own]


def scenario_load(ctx: Context) -> str:
    """The scenario's load model in words (several cabins of different loads: each, joined by "+")."""
    return "+".join(dict.fromkeys(ctx.scenario.cabin_loads))


def with_load(ctx: Context, load: str) -> dict:
    """The overrides that give every cabin the load model ``load``."""
    s = ctx.scenario
    return {f"{s.cabin_key(i)}.load": load for i in range(len(s.cabins))}


#: Explicit solve_ivp methods cannot carry the tail mass onto the anchor (its law R F = y_c - w_N
#: stiffens without bound as R -> 0 there: battery4 on DOP853 stopped 2 ms before the end): the
#: Galerkin run of the "mass" variant over the whole passage takes this implicit method instead, when a
#: cabin reaches the right anchor within the run (the line's do not: there LSODA took 224 s against
#: DOP853's 16 s, the two within 0.007 % of every filtered roller peak).
STIFF_END_SOLVER = "LSODA"
EXPLICIT_SOLVERS = ("RK45", "DOP853")


def reaches_anchor(ctx: Context) -> bool:
    """Whether a moving cabin reaches the right anchor within the run."""
    s = ctx.scenario
    return any(
        c.speed > 0 and c.position + v * s.simulation.duration >= s.rope.span
        for c, v in zip(s.cabins, s.horizontal_speeds)
    )


def variant_overrides(ctx: Context, model: str, load: str) -> dict:
    """Overrides of ``model``'s run of the load variant ``load`` over the scenario's whole duration."""
    overrides = with_load(ctx, load)
    g = ctx.scenario.galerkin
    explicit = g.residual_flexibility and g.solver in EXPLICIT_SOLVERS
    if model == "galerkin" and load == "mass" and explicit and reaches_anchor(ctx):
        overrides["galerkin.solver"] = STIFF_END_SOLVER
    return overrides


def _spec(ctx: Context, model: str, overrides: dict) -> RunSpec:
    return RunSpec(model, "dynamic", ctx.scenario.with_values(**overrides))


def gate_overrides(ctx: Context, model: str, load: str) -> dict:
    """Overrides of the run that gates ``load`` across the models: the load variant at a converged resolution."""
    overrides: dict = with_load(ctx, load)
    if load != "mass":
        return overrides
    s = ctx.scenario
    moving = [(c, v) for c, v in zip(s.cabins, s.horizontal_speeds) if c.speed > 0]
    if moving:  # until the first cabin is ANCHOR_MARGIN before the right anchor
        to_anchor = min((s.rope.span - ANCHOR_MARGIN - c.position) / v for c, v in moving)
        overrides["simulation.duration"] = min(s.simulation.duration, max(to_anchor, s.simulation.output_step))
    if model == "mbs":
        overrides.update(level_values("mbs.elements", MASS_ELEMENT_FACTOR * s.mbs.elements, s))
    return overrides


def _own_gate(ctx: Context) -> bool:
    """The mass variant's own runs gate it (the multibody mass on its tie, mbs.kink_compliance)."""
    return ctx.scenario.mbs.kink_compliance


def plan(ctx: Context) -> list[RunSpec]:
    specs = [_spec(ctx, "mbs", anchor_variant(ctx))]
    if ctx.scenario.has_support:
        specs += [_spec(ctx, m, contact_variant(ctx)) for m in MODELS]
    if ctx.scenario.has_cabin:
        for load in load_variants(ctx):
            specs += [_spec(ctx, m, variant_overrides(ctx, m, load)) for m in MODELS]
        if "mass" in load_variants(ctx) and not _own_gate(ctx):
            specs += [_spec(ctx, m, gate_overrides(ctx, m, "mass")) for m in MODELS]
    return specs


def build(ctx: Context) -> Section:
    sec = Section(
        KEY,
        "7 Modelling differences that are not errors",
        intro=(
            "The formulations differ on purpose in three places: the rope's tension (constant in the Galerkin string, "
            "elastic in the multibody rope), the contact (a point force at the sheave top against a rope wrapping a "
            "circle) and, by the user's choice, the cabin's load model. Each difference is quantified by runs that "
            "switch it off or swap it: both values and their difference are given below, in words and in the tables. "
            "They are effects of modelling choices, not errors, and are not checked. The one consistency check of "
            "this section: for every cabin load model both formulations must agree like in section 2, at a "
            "resolution where that load model is converged."
        ),
    )
    base = {m: ctx.dynamic(ctx.dynamic_spec(m)) for m in MODELS}
    if any(r is None for r in base.values()):
        return sec
    rocker = ctx.scenario.one_rocker
    effects: dict[str, dict[str, float]] = {}
    _anchor(ctx, sec, base, rocker, effects)
    if ctx.scenario.has_support:
        _contact(ctx, sec, base, rocker, effects)
    if ctx.scenario.has_cabin:
        _loads(ctx, sec, base, rocker, effects)
    if effects:
        sec.figures.append(_figure(ctx, effects))
    sec.intro, sec.notes = sec.intro + "\n\n" + sec.notes, ""  # the differences in words before the tables
    return sec


def _keys(r, rocker: bool) -> list[str]:
    q = quantities(r, rocker)
    return [k for k in SHOWN if k in q]


def _row(label: str, r, rocker: bool) -> list[str]:
    q = quantities(r, rocker)
    return [label] + [f"{q[k][1]:.5g}" for k in _keys(r, rocker)]


def _diff_row(label: str, r, ref, rocker: bool) -> list[str]:
    """Relative difference of r against ref per shown quantity, %."""
    return [label] + [f"{v:+.2f} %" for v in _changes(r, ref, rocker).values()]


def _changes(r, ref, rocker: bool) -> dict[str, float]:
    q, qr = quantities(r, rocker), quantities(ref, rocker)
    return {k: 100 * (q[k][1] / qr[k][1] - 1) if qr[k][1] else float("nan") for k in _keys(r, rocker)}


def _header(r, rocker: bool) -> list[str]:
    return ["run"] + _keys(r, rocker)


def _words(changes: dict[str, float]) -> str:
    """The changes of the peak deflection, rocker angle and filtered forces in words."""
    names = {
        "peak |w| under cabin [m]": "peak deflection under the cabin",
        "peak |rocker angle| [rad]": "peak rocker angle",
        "peak sheave 1 force, filtered [N]": "filtered sheave 1 force",
        "peak sheave 2 force, filtered [N]": "filtered sheave 2 force",
    }
    return ", ".join(f"{names[k]} {v:+.2f} %" for k, v in changes.items() if k in names)


def _anchor(ctx: Context, sec: Section, base: dict, rocker: bool, effects: dict) -> None:
    spec = _spec(ctx, "mbs", anchor_variant(ctx))
    other = ctx.dynamic(spec)
    anchor, swapped = ctx.scenario.rope.right_anchor, anchor_variant(ctx)["rope.right_anchor"]
    rows = [
        _row("galerkin (constant tension S)", base["galerkin"], rocker),
        _row(f"mbs, right anchor {anchor} (scenario)", base["mbs"], rocker),
        _diff_row(f"difference galerkin - mbs ({anchor})", base["galerkin"], base["mbs"], rocker),
    ]
    if other is None:
        sec.warnings.append(f"run failed: {spec.label}: {ctx.error(spec)}")
    else:
        rows += [
            _row(f"mbs, right anchor {swapped}", other, rocker),
            _diff_row(f"difference mbs {swapped} - mbs {anchor}", other, base["mbs"], rocker),
        ]
        change = _changes(other, base["mbs"], rocker)
        effects[f"mbs: anchor {swapped}\nagainst {anchor}"] = change
        sec.notes += (
            f"**Tension (constant against elastic):** the Galerkin string keeps the tension S = "
            f"{ctx.scenario.rope.tension:.0f} N; the multibody rope is elastic (EA = "
            f"{ctx.scenario.rope.axial_stiffness:.3g} N). With the scenario's {anchor} anchor the "
            "multibody rope's tension stays near S, which is what the Galerkin model assumes. Switching "
            f"the multibody anchor to {swapped} changes: {_words(change)}. "
        )
        tensions = [np.asarray(v) for k, v in other.extra.items() if "tension" in k]
        if tensions:
            sec.notes += (
                f"With the {swapped} anchor the multibody rope's tension (anchors and horizontal "
                f"component, both ends) ranges over {min(t.min() for t in tensions):.0f} .. "
                f"{max(t.max() for t in tensions):.0f} N, against the constant S of the Galerkin model; "
                "the Galerkin model has no such option, so this is the size of the effect it leaves "
                "out when the real rope is anchored. "
            )
        sec.notes += "\n\n"
    sec.tables.append(
        Table(
            "Constant tension against an elastic rope: values of both formulations and the differences (relative to "
            "the second-named run).",
            _header(base["mbs"], rocker),
            rows,
        )
    )


def _contact(ctx: Context, sec: Section, base: dict, rocker: bool, effects: dict) -> None:
    small = {m: ctx.dynamic(_spec(ctx, m, contact_variant(ctx))) for m in MODELS}
    radius = max(t.sheave_radius for t in ctx.scenario.towers)  # (one radius but in a scenario of several towers)
    rows = [_row(f"{m}, R = {radius:g} m (scenario)", base[m], rocker) for m in MODELS]
    rows.append(_diff_row(f"difference galerkin - mbs, R = {radius:g} m", base["galerkin"], base["mbs"], rocker))
    rows += [_row(f"{m}, R = {SMALL_RADIUS:g} m", r, rocker) for m, r in small.items() if r is not None]
    gaps: dict[str, metrics.PeakRow] = {}
    for label, pair in ((f"R = {radius:g} m", base), (f"R = {SMALL_RADIUS:g} m", small)):
        done = {m: r for m, r in pair.items() if r is not None}
        if len(done) == len(pair):
            gaps[label] = _worst(done["galerkin"], done["mbs"], rocker, ctx.scenario.rope.span)
    if all(r is not None for r in small.values()):
        rows.append(
            _diff_row(f"difference galerkin - mbs, R = {SMALL_RADIUS:g} m", small["galerkin"], small["mbs"], rocker)
        )
    for m, r in small.items():
        if r is not None:
            rows.append(_diff_row(f"difference {m} R = {SMALL_RADIUS:g} m - R = {radius:g} m", r, base[m], rocker))
            effects[f"{m}: R = {SMALL_RADIUS:g} m\nagainst {radius:g} m"] = _changes(r, base[m], rocker)
    own = {m: max(abs(v) for v in _changes(r, base[m], rocker).values()) for m, r in small.items() if r is not None}
    sec.notes += (
        "**Contact (point against circle):** the Galerkin force acts at the sheave top; the multibody "
        "rope wraps the circle and its contact point moves with the rope's slope. Shrinking the sheave to "
        f"R = {SMALL_RADIUS:g} m with its top height kept changes each formulation's peaks by at most "
        + ", ".join(f"{v:.2f} % ({m})" for m, v in own.items())
        + ". Largest galerkin-mbs difference over the larger peak (section 2's measure): "
        + "; ".join(f"{label}: {100 * w['max_diff_rel']:.2f} % ({w['signal']})" for label, w in gaps.items())
        + _contact_verdict(list(gaps.values()))
        + "\n\n"
    )
    sec.tables.append(
        Table(
            "Point against circle contact: both formulations at the scenario's sheave radius and at "
            f"R = {SMALL_RADIUS:g} m, and the differences.",
            _header(base["mbs"], rocker),
            rows,
        )
    )


def _contact_verdict(gaps: list[metrics.PeakRow]) -> str:
    """Whether the near-point sheave brings the formulations closer."""
    if len(gaps) < 2:
        return "."
    if gaps[1]["max_diff_rel"] < gaps[0]["max_diff_rel"]:
        return (
            ". The near-point sheave brings the formulations closer: the circle contact explains part of "
            "their difference."
        )
    return (
        ". The near-point sheave does not bring them closer, so the circle contact is not what separates the "
        "formulations at the scenario's radius. Their larger difference on the small sheave is not explained "
        "here (the multibody contact on a small sheave has not been studied for convergence in elements); the "
        "validated quantity is the scenario's sheave."
    )


def _gate(ctx: Context, sec: Section, load: str, rocker: bool, runs: dict) -> None:
    """Both formulations agree on ``load`` like in section 2 (its own converged runs for the mass)."""
    label = f"cabin load {load}"
    if load == "mass" and not _own_gate(ctx):
        specs = {m: _spec(ctx, m, gate_overrides(ctx, m, load)) for m in MODELS}
        runs = {m: ctx.dynamic(spec) for m, spec in specs.items()}
        failed = [m for m, r in runs.items() if r is None]
        if failed:
            sec.checks += [ctx.failed(KEY, f"{label}, converged resolution", specs[m]) for m in failed]
            return
        label += f" (mbs at {MASS_ELEMENT_FACTOR * ctx.scenario.mbs.elements} elements)"
    pair = common_dynamic(runs["galerkin"], runs["mbs"], rocker)
    sec.checks += metrics.dynamic_checks(KEY, pair, ("galerkin", "mbs"), ctx.scenario.rope.span, label=label)


def _loads(ctx: Context, sec: Section, base: dict, rocker: bool, effects: dict) -> None:
    load0 = scenario_load(ctx)
    rows = [_row(f"{m}, {load0} (scenario)", base[m], rocker) for m in MODELS]
    for load in load_variants(ctx):
        specs = {m: _spec(ctx, m, variant_overrides(ctx, m, load)) for m in MODELS}
        runs = {m: ctx.dynamic(spec) for m, spec in specs.items()}
        for m, r in runs.items():
            if r is None:
                sec.checks.append(ctx.failed(KEY, f"cabin load {load}", specs[m]))
                continue
            rows += [_row(f"{m}, {load}", r, rocker), _diff_row(f"difference {m} {load} - {load0}", r, base[m], rocker)]
            effects[f"{m}: {load}\nagainst {load0}"] = _changes(r, base[m], rocker)
        ga, mb = runs["galerkin"], runs["mbs"]
        if mb is None or ga is None:
            continue
        rows.append(_diff_row(f"difference galerkin - mbs, {load}", ga, mb, rocker))
        _gate(ctx, sec, load, rocker, runs)
    sec.tables.append(
        Table(
            "The cabin's load model: a moving weight (force), an inertial mass on the rope (mass), "
            "a mass on the suspension spring (oscillator); values and differences.",
            _header(base["mbs"], rocker),
            rows,
        )
    )


def _worst(a: DynamicResult, b: DynamicResult, rocker: bool, span: float) -> metrics.PeakRow:
    p = common_dynamic(a, b, rocker)
    return max(
        (r for r in metrics.peak_rows(p, metrics.checked_window(p, span)) if r["kind"] != "force"),
        key=lambda r: r["max_diff_rel"],
    )


def _figure(ctx: Context, effects: dict[str, dict[str, float]]):
    """Bar chart: relative change of each peak quantity for each modelling switch."""
    labels = list(effects)
    keys = [k for k in SHOWN[1:] if all(k in e for e in effects.values())]
    fig = Figure(figsize=(8, 4.4), layout="constrained")
    ax = fig.subplots()
    width = 0.8 / max(len(keys), 1)
    x = np.arange(len(labels))
    cols: dict[str, np.ndarray] = {"case": np.arange(len(labels))}
    for j, k in enumerate(keys):
        values = np.array([effects[lab][k] for lab in labels])
        ax.bar(x + (j - (len(keys) - 1) / 2) * width, values, width, label=k.replace("peak ", ""))
        cols[k] = values
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xticks(x, labels, fontsize="x-small")
    ax.set_ylabel("change of the peak [%]")
    ax.set_title("Effect of each modelling choice on the peaks (run against the scenario's run)", fontsize="medium")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize="x-small")
    return save(
        ctx.fig_dir,
        "modelling_effects",
        fig,
        cols,
        "Relative change of the peak deflection under the cabin, rocker angle and filtered sheave forces "
        "when one modelling choice is swapped (cases: " + "; ".join(lab.replace("\n", " ") for lab in labels) + ").",
    )
