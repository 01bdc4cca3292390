"""Section 2: the dynamic run of the scenario, both formulations on one grid."""

from __future__ import annotations

import dataclasses

import numpy as np

from ropeway_spec.results import DynamicResult
from ropeway_spec.scenario import Scenario
from validation import filters, metrics, tolerances
from validation.cache import RunSpec
from validation.compare import DynamicPair, common_dynamic
from validation.outputs import rollers
from validation.sections import Section, Table, convergence
from validation.sections.context import MODELS, Context
from validation.sections.figures import maps, overlay, save

KEY = "dynamic"
#: Time rows of the space-time maps (figure and CSV), enough for the figure's pixels.
MAP_ROWS = 300
#: Sections whose planned runs this one reads too (the peak table's convergence column: section 5's).
READS = (convergence,)


def plan(ctx: Context) -> list[RunSpec]:
    return [ctx.dynamic_spec(m) for m in MODELS]


def pair(ctx: Context) -> DynamicPair | None:
    """Both dynamic runs on the common grid, None when one failed."""
    a, b = (ctx.dynamic(ctx.dynamic_spec(m)) for m in MODELS)
    if a is None or b is None:
        return None
    return common_dynamic(a, b, with_rocker=ctx.scenario.one_rocker)


def _cabins_text(s) -> str:
    """The cabins in words: load, mass, start and speed of each."""
    words = [f"({c.load}, {c.mass:g} kg) enters at {c.position:g} m at {c.speed:g} m/s" for c in s.cabins]
    if len(words) == 1:
        return "The cabin " + words[0]
    return f"{len(words)} cabins: " + ", ".join(f"cabin {k + 1} {w}" for k, w in enumerate(words))


def build(ctx: Context) -> Section:
    """The section; its peak table says per force signal how converged its peak is (section 5's studies)."""
    force_convergence = convergence.force_notes(ctx)
    s = ctx.scenario
    sec = Section(
        KEY,
        "2 Dynamic run",
        intro=(
            f"{_cabins_text(s)}; {s.simulation.duration:g} s sampled every {s.simulation.output_step:g} s. Both runs are on the contract's "
            "output grid t_k = k dt (asserted identical, not resampled). Deflections and the rocker angle are checked "
            "as the largest difference over the larger peak. Contact forces are shown raw and low-pass filtered "
            f"({filters.describe()}); only the filtered forces are checked, because raw penalty-contact peaks ring "
            "and are not converged (see the convergence column of the peak table). The checks end when the (first) cabin is "
            f"{tolerances.ANCHOR_EXCLUSION_M:g} m before the right anchor (grey in the figures; why: validation/"
            "tolerances.py); the peak table covers the whole run."
        ),
    )
    p = pair(ctx)
    if p is None:
        sec.checks += [
            ctx.failed(KEY, f"dynamic {m}", ctx.dynamic_spec(m))
            for m in MODELS
            if ctx.dynamic(ctx.dynamic_spec(m)) is None
        ]
        return sec
    sec.checks += metrics.dynamic_checks(KEY, p, MODELS, ctx.scenario.rope.span)
    key = {f"dyn_{_slug(name)}.png" for name in key_signals(p)}
    sec.figures += [dataclasses.replace(f, key=f.png.name in key) for f in figures(ctx, p, "dyn")]
    sec.tables.append(dataclasses.replace(peak_table(p, force_convergence, s.rope.span), key=True))
    runs = [r for r in (ctx.dynamic(ctx.dynamic_spec(m)) for m in MODELS) if r is not None]
    if s.sheave_count:
        sec.tables.append(roller_table(s, runs))
    if s.beam_count > 1:
        sec.tables.append(beam_table(s, runs))
    return sec


def beam_table(s: Scenario, runs: list[DynamicResult]) -> Table:
    """Per beam (beam_angles order: tower by tower, level by level, left to right) and formulation: the
    static angle, the largest and smallest over the whole run and their swing, mrad; then the largest
    difference between the two formulations over the run (not a check: the roller forces are checked)."""
    where = [(i + 1, j + 1) for i, t in enumerate(s.towers) for j in range(t.beam_count)]
    head = ["beam", "tower", "beam of tower", "model", "static [mrad]", "max [mrad]", "min [mrad]", "swing [mrad]"]
    rows = []
    for b, (tower, own) in enumerate(where):
        for r in runs:
            angle = 1e3 * r.beam_angles[:, b]
            values = (1e3 * r.static.beam_angles[b], angle.max(), angle.min(), angle.max() - angle.min())
            rows.append([str(b + 1), str(tower), str(own), r.model, *(f"{v:.3f}" for v in values)])
        if len(runs) == 2 and runs[0].beam_angles.shape == runs[1].beam_angles.shape:
            gap = 1e3 * np.abs(runs[0].beam_angles[:, b] - runs[1].beam_angles[:, b]).max()
            rows.append([str(b + 1), str(tower), str(own), "largest difference", "", "", "", f"{gap:.3f}"])
    return Table(
        "Per beam over the whole run (beams numbered tower by tower, level by level, left to right; angles "
        "from the horizontal, counter-clockwise positive): the static angle with the cabin at its start, the "
        "largest and smallest angle and their swing, and the largest difference between the formulations "
        "(on the common output times; reported, not checked).",
        head,
        rows,
    )


def roller_table(s: Scenario, runs: list[DynamicResult]) -> Table:
    """Per roller (left to right over all towers) and formulation: static force, raw peak and minimum,
    20 Hz filtered peak, dynamic factor and lift-off time over the whole run (outputs.rollers)."""
    several = len(s.towers) > 1
    head = ["roller", *(["tower", "roller of tower"] if several else []), "model"]
    head += ["static [N]", "peak [N]", "min [N]", "peak filtered [N]", "dynamic factor", "lift-off [s]"]
    rows, tables = [], [(r, rollers(r, s)) for r in runs]
    for i in range(s.sheave_count):
        for r, table in tables:
            row = table[i]
            where = [str(row["tower"]), str(row["tower_roller"])] if several else []
            factor = row["dynamic_factor"]
            rows.append(
                [str(i + 1), *where, r.model]
                + [f"{row[k]:.1f}" for k in ("static_force_N", "peak_force_N", "min_force_N", "peak_filtered_force_N")]
                + ["-" if factor is None else f"{factor:.3f}", f"{row['liftoff_time_s']:.3f}"]
            )
    return Table(
        "Per roller over the whole run (rollers numbered left to right"
        + (" over all towers" if several else "")
        + "): the static force with the cabin at its start, raw peak and minimum, 20 Hz filtered peak, "
        "dynamic factor (filtered peak over static) and the time without load.",
        head,
        rows,
    )


def key_signals(p: DynamicPair) -> list[str]:
    """The signals an engineer reads first: the deflection under the cabin, the rocker angle, and the
    filtered force of the sheave with the largest filtered peak."""
    names = [s.name for s in p.signals if s.name in ("w under cabin", "w under cabin 1", "rocker angle")]
    forces = [s for s in p.signals if s.kind == "filtered force"]
    if forces:
        names.append(max(forces, key=lambda s: float(np.max(np.abs(s.a)))).name)
    return names


def figures(ctx: Context, p: DynamicPair, prefix: str) -> list:
    """One figure per compared signal (forces raw and filtered together) and the maps."""
    refs = []
    keep = metrics.checked_window(p, ctx.scenario.rope.span)
    unchecked = float(p.t[keep][-1]) if keep.any() and not keep.all() else None
    for sig in p.signals:
        if sig.kind == "force":
            continue
        slug = f"{prefix}_{_slug(sig.name)}"
        curves = {MODELS[0]: sig.a, MODELS[1]: sig.b}
        cols = {"t": p.t, "cabin_x": p.cabin_x, f"{MODELS[0]}": sig.a, f"{MODELS[1]}": sig.b}
        raw = None
        scale, unit = (np.degrees(1.0), "deg") if sig.unit == "rad" else (1e-3, "kN") if sig.unit == "N" else (1.0, "m")
        if sig.kind == "filtered force":
            base = p.signal(sig.name.replace(", filtered", ""))
            raw = {MODELS[0]: base.a, MODELS[1]: base.b}
            cols |= {f"{MODELS[0]}_raw": base.a, f"{MODELS[1]}_raw": base.b}
        fig = overlay(
            p.t,
            curves,
            f"{sig.name.replace(', filtered', '')} [{unit}]",
            sig.name,
            raw=raw,
            scale=scale,
            unchecked_from=unchecked,
        )
        refs.append(
            save(
                ctx.fig_dir,
                slug,
                fig,
                cols,
                f"{sig.name}: both formulations, difference below"
                + (" (of the filtered forces; raw forces drawn light)" if raw else "")
                + ("; grey: the cabin's last metres before the anchor, shown but not checked." if unchecked else "."),
            )
        )
    stride = max(1, len(p.t) // MAP_ROWS)  # the map is drawn (and stored) on every stride-th sample
    t, a, b = p.t[::stride], p.map_a[::stride], p.map_b[::stride]
    paths = p.cabin_x if p.cabin_paths is None else p.cabin_paths
    fig = maps(p.map_x, t, {MODELS[0]: a, MODELS[1]: b}, paths[::stride])
    cols = {"t": t} | {f"{m}_w_at_{x:g}": w[:, j] for m, w in zip(MODELS, (a, b)) for j, x in enumerate(p.map_x)}
    refs.append(
        save(
            ctx.fig_dir,
            f"{prefix}_map",
            fig,
            cols,
            "Space-time deflection maps w(x, t) of both formulations and their difference; dotted: cabin "
            f"(every {stride}. output sample).",
        )
    )
    return refs


def peak_table(p: DynamicPair, convergence: dict[str, str], span: float) -> Table:
    """Peaks with times, RMS and max differences (checked window), and how converged force peaks are."""
    keep = metrics.checked_window(p, span)
    rows = []
    for r in metrics.peak_rows(p, keep):
        factor = 1e3 if r["unit"] == "rad" else 1.0
        unit = "mrad" if r["unit"] == "rad" else r["unit"]
        rows.append(
            [
                f"{r['signal']} [{unit}]",
                f"{r['peak_a'] * factor:.5g}",
                f"{r['t_peak_a']:.3f}",
                f"{r['peak_b'] * factor:.5g}",
                f"{r['t_peak_b']:.3f}",
                f"{r['rms_diff'] * factor:.3g}",
                f"{r['max_diff'] * factor:.3g}",
                f"{100 * r['max_diff_rel']:.2f} %",
                f"{r['max_diff_all'] * factor:.3g}",
                convergence.get(r["signal"], ""),
            ]
        )
    end = float(p.t[keep][-1]) if keep.any() else 0.0
    return Table(
        f"Peaks (largest magnitude, signed) and their times, RMS and max differences on the common grid, "
        f"t <= {end:.3f} s (the checked window); the max difference over the whole run beside them. Peak "
        "convergence: change of the peak between the two finest levels of each study (section 5).",
        [
            "signal",
            "peak G",
            "t G [s]",
            "peak M",
            "t M [s]",
            "RMS diff",
            "max diff",
            "max diff / peak",
            "max diff, whole run",
            "peak convergence",
        ],
        rows,
    )


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in name).strip("_").replace("__", "_")
