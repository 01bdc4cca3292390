"""Section 9 of carriage scenarios: the carriage's limiting case, the cable way.

On a rigid straight rope inclined at the cable way's alpha, with no tower,
both formulations' carriage must reproduce the cable-way cabin of the second
source (cableway.ode) within cableway.limit.TOLERANCE of each
signal's peak. The rigid runs are planned (cached, in parallel); the cable way
itself is cheap and runs here.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from cableway import limit, ode
from ropeway_spec.scenario import Scenario
from validation.cache import RunSpec
from validation.checks import relative
from validation.sections import FigureRef, Section, Table
from validation.sections.context import MODELS, Context
from validation.sections.figures import COLORS, save

KEY = "vehicle"


def applies(scenario: Scenario) -> bool:
    """The section belongs to carriage scenarios only (a carriage is always the only cabin)."""
    return scenario.cabins[0].load == "carriage"


def rigid_spec(ctx: Context, model: str) -> RunSpec:
    """The carriage of the validated scenario on the rigid inclined rope (its own fixed discretisation)."""
    return RunSpec(model, "dynamic", limit.rigid_scenario(ctx.scenario))


def plan(ctx: Context) -> list[RunSpec]:
    return [rigid_spec(ctx, m) for m in MODELS] if applies(ctx.scenario) else []


def build(ctx: Context) -> Section:
    scenario = limit.rigid_scenario(ctx.scenario)
    sec = Section(KEY, "9 The carriage on a rigid rope: the cable way", intro=_intro(scenario))
    runs = {m: ctx.dynamic(rigid_spec(ctx, m)) for m in MODELS}
    if any(r is None for r in runs.values()):
        sec.checks += [ctx.failed(KEY, "rigid-rope carriage", rigid_spec(ctx, m)) for m, r in runs.items() if r is None]
        return sec
    reference = ode.simulate(limit.cableway_of(scenario))
    pairs = {m: limit.signal_pairs(scenario, r, reference) for m, r in runs.items() if r is not None}
    rows = []
    for name, unit in limit.SIGNALS.items():
        peak = float(np.max(np.abs(pairs[MODELS[0]][name][1])))
        row = [name, f"{peak:.4g} {unit}"]
        for model in MODELS:
            value, ref = pairs[model][name]
            worst = int(np.argmax(np.abs(value - ref)))
            check = relative(
                KEY,
                f"{model} carriage against the cable way: {name}",
                unit,
                float(value[worst]),
                float(ref[worst]),
                limit.TOLERANCE,
                "largest difference over the run against the cable way's peak of the signal",
                scale=peak,
            )
            sec.checks.append(check)
            row.append(f"{check.difference:.2e}")
        rows.append(row)
    header = ["signal", "cable-way peak", *(f"{m} max diff / peak" for m in MODELS)]
    sec.tables.append(Table("Largest difference to the cable way, relative to its peak", header, rows))
    sec.figures.append(_figure(ctx, reference.t, pairs))
    return sec


def _intro(scenario) -> str:
    rope, cabin = scenario.rope, scenario.cabin
    alpha = np.degrees(np.arctan(rope.chord_slope))
    return (
        f"The validated scenario's vehicle on a straight rope of {rope.span:g} m horizontal span rising "
        f"{rope.right_height:.4g} m (alpha = {alpha:.4g} deg, the cable way's), made rigid (tension "
        f"{rope.tension:.3g} N, {rope.mass_per_length:g} kg/m, no damping) and with no tower, driven from "
        f"{cabin.position:g} m at {cabin.speed:.4g} m/s along the rope (a step, as the drum of the second "
        f"source). The cable-way cabin (`ropeway cableway`, equations of motion) with the same masses, "
        f"stiffnesses, dampings and w0 R = {cabin.speed:.4g} m/s is the reference; each formulation must "
        f"stay within {limit.TOLERANCE:.1%} of the reference's peak of every signal. Travel, excursion and "
        "the towing spring's stretch are along the rope."
    )


def _figure(ctx: Context, t: np.ndarray, pairs: dict) -> FigureRef:
    names = list(limit.SIGNALS)[1:]
    fig = Figure(figsize=(8, 6.5), layout="constrained")
    axes = fig.subplots(len(names), 1, sharex=True)
    columns: dict[str, np.ndarray] = {"t": t}
    for ax, name in zip(axes, names):
        ref = pairs[MODELS[0]][name][1]
        ax.plot(t, ref, color="k", lw=2.2, alpha=0.35, label="cable way")
        columns[f"{name} cable way"] = ref
        for i, model in enumerate(MODELS):
            ax.plot(t, pairs[model][name][0], color=COLORS.get(model), lw=1.0, ls="-" if i == 0 else "--", label=model)
            columns[f"{name} {model}"] = pairs[model][name][0]
        ax.set_ylabel(f"{name} [{limit.SIGNALS[name]}]", fontsize="small")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title("Carriage on a rigid inclined rope against the cable way", fontsize="medium")
    caption = "The rigid-rope carriage of both formulations over the cable-way cabin (grey)."
    return save(ctx.fig_dir, "vehicle_cableway_limit", fig, columns, caption)
