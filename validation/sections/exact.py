"""Section 4: both formulations against exact string solutions."""

from __future__ import annotations

import numpy as np

from ropeway_spec.results import DynamicResult
from ropeway_spec.scenario import Scenario, load_scenario
from validation import exact, metrics
from validation.cache import RunSpec
from validation.sections import Section, Table
from validation.sections.context import MODELS, Context
from validation.sections.figures import COLORS, save

KEY = "exact"
#: The seed's level-1 static cases: (cabin mass kg, position m, the seed's max deflection m or None).
LEVEL1_CASES = ((400.0, 25.0, 0.35), (800.0, 25.0, 0.6), (400.0, 75.0, None))
#: Free vibration for the frequencies: a weight leaves the bare string at the
#: right anchor; the probe sits where the first modes all move (not a node).
#: Right anchor height of the inclined self-weight case, m (chord slope 0.1 on the 100 m bare string).
INCLINE_HEIGHT = 10.0
RELEASE = {"cabin.position": 96.0, "cabin.speed": 20.0, "output.probes": [37.0], "simulation.duration": 6.0}
FIT_MODES, SHOWN_MODES = 12, 5
#: The inertial mass entering the bare string: (mass kg, speed m/s). The multibody
#: model's first Newton step fails for 800 kg entering at the anchor, so the
#: heavier masses are held in the Galerkin tests only (tests/galerkin/test_moving_mass.py).
MOVING_MASS_CASES = ((400.0, 20.0), (200.0, 20.0), (400.0, 40.0))


def self_weight(ctx: Context) -> Scenario:
    """The bare string without a cabin."""
    return ctx.settle(load_scenario("bare-string").with_values(**{"cabin.load": "none"}))


def inclined(ctx: Context) -> Scenario:
    """The bare string without a cabin on an inclined chord (right anchor INCLINE_HEIGHT up, fixed)."""
    overrides = {"cabin.load": "none", "rope.right_height": INCLINE_HEIGHT, "rope.right_anchor": "fixed"}
    return ctx.settle(load_scenario("bare-string").with_values(**overrides))


def level1(ctx: Context, mass: float, position: float) -> Scenario:
    """A seed level-1 static case."""
    return ctx.settle(load_scenario("level1").with_values(**{"cabin.mass": mass, "cabin.position": position}))


def moving(ctx: Context) -> Scenario:
    """The moving constant force on the bare string (counterweight anchor)."""
    return ctx.settle(load_scenario("bare-string"))


def release(ctx: Context) -> Scenario:
    """A free vibration of the bare string after the weight has left."""
    return ctx.settle(load_scenario("bare-string").with_values(**RELEASE))


def moving_mass(ctx: Context, mass: float, speed: float) -> Scenario:
    """An inertial mass entering the bare string at x = 0, run until the first reflection returns."""
    base = load_scenario("bare-string")
    rope = base.rope
    t_ref = exact.first_reflection_time(rope.span, rope.tension, rope.mass_per_length, speed)
    return ctx.settle(
        base.with_values(
            **{
                "cabin.load": "mass",
                "cabin.mass": mass,
                "cabin.speed": speed,
                "cabin.position": 0.0,
                "simulation.duration": np.floor(t_ref * 1000.0) / 1000.0,
                "simulation.output_step": 0.001,
            }
        )
    )


def plan(ctx: Context) -> list[RunSpec]:
    specs = [RunSpec(m, "static", s) for s in (self_weight(ctx), inclined(ctx)) for m in MODELS]
    specs += [RunSpec(m, "static", level1(ctx, mass, x)) for mass, x, _ in LEVEL1_CASES for m in MODELS]
    specs += [RunSpec(m, "dynamic", s) for s in (moving(ctx), release(ctx)) for m in MODELS]
    specs += [RunSpec(m, "dynamic", moving_mass(ctx, *case)) for case in MOVING_MASS_CASES for m in MODELS]
    return specs


def build(ctx: Context) -> Section:
    sec = Section(
        KEY,
        "4 Exact solutions",
        intro=(
            "Both formulations against closed-form solutions of the constant-tension string (validation.exact): "
            "self-weight sag (also on a chord rising 10 m over the 100 m span, fixed anchors: the parabola about "
            "the chord under the weight per horizontal metre mu g sqrt(1 + (h/L)^2)), the seed's level-1 static cases (two fixed sheaves at 50 m and 60 m, supports as "
            "springs of the contact stiffness at the sheave tops), the string frequencies, and a constant force "
            "crossing a bare string with a counterweight anchor (modal series; and the exact deflection under the "
            "load w = -P v t / (S (1 + v/c)) until the wave reflected at the far anchor returns, t = 2 L / (c + v)); "
            "and an inertial mass entering the bare string, against the exact solution of the integral equation for "
            "its force until that reflection (the string's Green's function in time: a functional differential "
            "equation in the force, the self-weight sag entering as the effective gravity g (1 + v^2/c^2))."
        ),
    )
    _statics(ctx, sec)
    _frequencies(ctx, sec)
    _moving_force(ctx, sec)
    _moving_mass(ctx, sec)
    return sec


def _moving_mass(ctx: Context, sec: Section) -> None:
    rows, shown = [], {}
    for mass, speed in MOVING_MASS_CASES:
        s = moving_mass(ctx, mass, speed)
        for m in MODELS:
            spec = RunSpec(m, "dynamic", s)
            r = ctx.dynamic(spec)
            if r is None:
                sec.checks.append(ctx.failed(KEY, f"moving mass {mass:g} kg at {speed:g} m/s", spec))
                continue
            checks = metrics.moving_mass_checks(KEY, s, r)
            sec.checks += checks
            rows.append([f"{mass:g} kg, {speed:g} m/s", m, *(f"{100 * c.difference:.3f} %" for c in checks)])
            if (mass, speed) == MOVING_MASS_CASES[0]:
                shown[m] = (s, r)
    sec.tables.append(
        Table(
            "Inertial mass entering the bare string: largest difference from the exact solution "
            "over its peak, up to the first reflection.",
            ["case", "model", "w under the mass", "filtered force"],
            rows,
        )
    )
    if shown:
        sec.figures.append(_mass_figure(ctx, shown))


def _mass_figure(ctx, shown):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 5), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    s, r0 = next(iter(shown.values()))
    keep, w, F = metrics.moving_mass_reference(s, r0)
    t = r0.t[keep]
    top.plot(t, w, color="k", lw=2.2, alpha=0.35, label="exact")
    bottom.plot(t, F, color="k", lw=2.2, alpha=0.35, label="exact")
    cols = {"t": t, "w_exact": w, "force_exact": F}
    for k, (m, (_, r)) in enumerate(shown.items()):
        ls = "-" if k == 0 else "--"
        top.plot(t, r.rope_w_at_cabin[keep], color=COLORS[m], ls=ls, lw=1, label=m)
        bottom.plot(t, r.cabin_force[keep], color=COLORS[m], ls=ls, lw=0.6, alpha=0.6, label=f"{m} (raw)")
        cols[f"w_{m}"], cols[f"force_{m}"] = r.rope_w_at_cabin[keep], r.cabin_force[keep]
    top.set_ylabel("w under the mass [m]")
    bottom.set_ylabel("force on the rope [N]")
    bottom.set_xlabel("t [s]")
    top.set_title(f"Mass of {s.cabin.mass:g} kg entering the bare string at {s.cabin.speed:g} m/s", fontsize="medium")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small")
    return save(
        ctx.fig_dir,
        "exact_moving_mass",
        fig,
        cols,
        "Moving mass: deflection under it and its force on the rope against the exact solution, until the "
        "wave reflected at the far anchor returns.",
    )


def _statics(ctx: Context, sec: Section) -> None:
    rows = []
    cases: list[tuple[str, Scenario, float | None]] = [("self-weight, bare string", self_weight(ctx), None)]
    cases.append((f"self-weight, chord rising {INCLINE_HEIGHT:g} m", inclined(ctx), None))
    cases += [(f"level 1, {mass:g} kg at {x:g} m", level1(ctx, mass, x), seed) for mass, x, seed in LEVEL1_CASES]
    for label, scenario, seed in cases:
        for m in MODELS:
            spec = RunSpec(m, "static", scenario)
            r = ctx.static(spec)
            if r is None:
                sec.checks.append(ctx.failed(KEY, label, spec))
                continue
            sec.checks += metrics.exact_static_checks(KEY, f"{label} ({m})", scenario, r)
            w_exact, _ = metrics.exact_static_solution(scenario, r.x)
            w_exact = w_exact - scenario.rope.chord_slope * r.x  # the sag below the chord
            rows.append(
                [
                    label,
                    m,
                    f"{r.max_sag:.5f}",
                    f"{-np.min(w_exact):.5f}",
                    f"{100 * (r.max_sag / -np.min(w_exact) - 1):+.3f} %",
                    "" if seed is None else f"{seed:g}",
                ]
            )
    sec.tables.append(
        Table(
            "Static cases: max sag of each formulation against the exact string (and the seed's rounded value).",
            ["case", "model", "max sag [m]", "exact [m]", "difference", "seed [m]"],
            rows,
        )
    )


def _frequencies(ctx: Context, sec: Section) -> None:
    s = release(ctx)
    rope = s.rope
    f_exact = exact.string_frequencies(
        np.arange(1, FIT_MODES + 1), rope.span, rope.tension, rope.mass_per_length, rope.bending_stiffness
    )
    rows = []
    for m in MODELS:
        spec = RunSpec(m, "dynamic", s)
        r = ctx.dynamic(spec)
        if r is None:
            sec.checks.append(ctx.failed(KEY, "frequencies", spec))
            continue
        free = r.t >= (rope.span - s.cabin.position) / s.cabin.speed + 0.1  # after the weight has left
        fitted = metrics.fit_frequencies(r.t[free], r.probe_w[free, 0], f_exact * 1.01)[:SHOWN_MODES]
        sec.checks += metrics.frequency_checks(KEY, s, m, fitted)
        rows += [
            [m, str(n + 1), f"{f:.5f}", f"{fe:.5f}", f"{100 * (f / fe - 1):+.4f} %"]
            for n, (f, fe) in enumerate(zip(fitted, f_exact))
        ]
    sec.tables.append(
        Table(
            f"String frequencies identified from the free vibration at x = {s.output.probes[0]:g} m after a weight "
            f"has left the bare string (least-squares fit of {FIT_MODES} sinusoids, first {SHOWN_MODES} checked).",
            ["model", "n", "f [Hz]", "exact [Hz]", "difference"],
            rows,
        )
    )


def _moving_force(ctx: Context, sec: Section) -> None:
    s = moving(ctx)
    rope, cab = s.rope, s.cabin
    force = cab.mass * s.simulation.gravity
    t_ref = exact.first_reflection_time(rope.span, rope.tension, rope.mass_per_length, cab.speed)
    runs: dict[str, DynamicResult | None] = {}
    for m in MODELS:
        spec = RunSpec(m, "dynamic", s)
        r = runs[m] = ctx.dynamic(spec)
        if r is None:
            sec.checks.append(ctx.failed(KEY, "moving force", spec))
            continue
        sec.checks.append(metrics.under_load_check(KEY, s, r))
        sec.checks += metrics.modal_series_checks(KEY, s, r)
    done = {m: r for m, r in runs.items() if r is not None}
    if not done:
        return
    r0 = next(iter(done.values()))
    keep = r0.t <= rope.span / cab.speed
    t = r0.t[keep]
    under = exact.moving_force_under_load(t, rope.tension, rope.mass_per_length, force, cab.speed)
    modal = exact.moving_force_modal(
        np.concatenate([r0.probe_x, [0.0]]), t, rope.span, rope.tension, rope.mass_per_length, force, cab.speed
    )
    sec.figures.append(_figure(ctx, t, t_ref, under, modal[:, :-1], r0.probe_x, done, keep))


def _figure(ctx, t, t_ref, under, modal, probe_x, runs, keep):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 6), layout="constrained")
    top, mid, bottom = fig.subplots(3, 1, sharex=True, height_ratios=[2, 2, 1.2])
    early = t <= t_ref
    top.plot(t[early], under[early], color="k", lw=2.2, alpha=0.35, label="exact under load")
    cols = {"t": t, "w_under_exact": np.where(early, under, np.nan)}
    for i, x in enumerate(probe_x):
        mid.plot(t, modal[:, i], color="k", lw=2.2, alpha=0.35, label="modal series" if i == 0 else None)
        cols[f"w_at_{x:g}_modal"] = modal[:, i]
    for k, (m, r) in enumerate(runs.items()):
        ls = "-" if k == 0 else "--"
        w_under = r.rope_w_at_cabin[keep] - np.interp(r.cabin_x[keep], r.static.x, r.static.w)
        w_probe = r.probe_w[keep] - np.interp(r.probe_x, r.static.x, r.static.w)
        top.plot(t, w_under, color=COLORS[m], ls=ls, lw=1, label=m)
        bottom.plot(t[early], w_under[early] - under[early], color=COLORS[m], ls=ls, lw=1, label=m)
        cols[f"w_under_{m}"] = w_under
        for i, x in enumerate(probe_x):
            mid.plot(t, w_probe[:, i], color=COLORS[m], ls=ls, lw=1, label=m if i == 0 else None)
            cols[f"w_at_{x:g}_{m}"] = w_probe[:, i]
    top.axvline(t_ref, color="grey", ls=":", lw=1)
    top.set_ylabel("w under load [m]")
    mid.set_ylabel("w at probes [m]")
    bottom.set_ylabel("model - exact [m]", fontsize="small")
    bottom.set_xlabel("t [s]")
    top.set_title(
        "Moving force on a bare string (w from the self-weight line); dotted: t = 2L/(c+v)", fontsize="medium"
    )
    for ax in (top, mid, bottom):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small")
    return save(
        ctx.fig_dir,
        "exact_moving_force",
        fig,
        cols,
        "Moving force: deflection under the load against the exact early-time solution, probes against the "
        "modal series; model minus exact under the load below (until the first reflection).",
    )
