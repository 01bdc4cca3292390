"""study.html (the validation report's look and renderer), study.json and the figures of a study.

Everything is written into a staging folder and moved into place together
(validation.outputs.staged_output): a reader never sees half a report.
"""

from __future__ import annotations

import html
import json
import math
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from ropeway_spec.results import _jsonable
from studies import figures
from studies.design import Run, row_code_version
from studies.engine import EngineStats
from studies.resonance import Resonance, resonances
from studies.spec import Study
from studies.store import runs_csv
from validation import report as look
from validation import tolerances
from validation.cache import model_code_version
from validation.checks import Check, relative
from validation.outputs import staged_output
from validation.provenance import provenance
from validation.sections import FigureRef, Section, Table

#: Metrics compared between the models at common points, with the agreement budget of their kind.
CROSS_CHECKED = {
    "peak_sheave{i}_force_filtered": tolerances.FILTERED_FORCE_REL,
    "dynamic_factor_sheave{i}": tolerances.FILTERED_FORCE_REL,
    "peak_rocker_angle": tolerances.DYNAMIC_REL,
    "peak_w_under_cabin": tolerances.DYNAMIC_REL,
}


def write(
    out: Path,
    study: Study,
    runs: list[Run],
    rows: dict[str, dict[str, Any]],
    table: str,
    stats: EngineStats,
    command_line: str,
    wall: float,
    extra: Callable[[Path], list[Section]] | None = None,
    extra_json: dict[str, Any] | None = None,
    with_results: bool = True,
) -> None:
    """Write runs.csv, study.json, study.html and figures/ into ``out``.

    ``extra(stage)`` builds the sections of an optimisation or a fit (its figures into the stage);
    ``with_results`` adds the figures of the metrics against the parameters (grid and sample).
    """
    created = datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S UTC")
    with staged_output(out, keep=("rows", "series")) as stage:  # the row store and saved series stay
        (stage / "runs.csv").write_text(table)
        sections = [
            overview(study, runs, rows),
            *(results(stage, study, runs, rows) if with_results else []),
            *(extra(stage) if extra else []),
        ]
        meta = look.ReportMeta(
            study.title, command_line, created, provenance(), settings(study, stats, wall), study.scenario.to_dict(), []
        )
        (stage / "study.json").write_text(
            json.dumps(
                _jsonable(study_json(study, runs, rows, stats, meta, extra_json or {})), indent=1, allow_nan=False
            )
            + "\n"
        )
        (stage / "study.html").write_text(html_page(stage, sections, meta))


def write_evaluations(
    out: Path,
    study: Study,
    runs: list[Run],
    rows: dict[str, dict[str, Any]],
    keys: list[str],
    produced: tuple[EngineStats, str, float],
    section: Callable[[Path], Section],
    extra_json: dict[str, Any],
) -> None:
    """The report of an optimisation or a fit: every evaluation in runs.csv (parameter columns ``keys``),
    the kind's own ``section(stage)`` instead of the metric figures, ``extra_json`` added to study.json.

    ``produced``: the engine's figures, the command line and the total wall time (s).
    """
    stats, command_line, wall = produced
    table = runs_csv(runs, rows, keys)
    extra = [section]
    write(
        out,
        study,
        runs,
        rows,
        table,
        stats,
        command_line,
        wall,
        lambda stage: [f(stage) for f in extra],
        extra_json,
        False,
    )


def study_json(
    study: Study,
    runs: list[Run],
    rows: dict[str, dict[str, Any]],
    stats: EngineStats,
    meta: look.ReportMeta,
    extra: dict[str, Any],
) -> dict[str, Any]:
    """The study as resolved, versions, the cluster used and the run keys."""
    return {
        "study": study.to_dict(),
        "command": meta.command,
        "created": meta.created,
        **meta.provenance,
        "code_versions": {**{m: model_code_version(m) for m in {r.model for r in runs}}, "rows": row_code_version()},
        "cluster": stats.to_dict(),
        "runs": [
            {
                "index": r.index,
                "model": r.model,
                "key": r.key,
                "point": dict(r.point),
                "status": rows[r.key]["status"] if r.key in rows else "missing",
            }
            for r in runs
        ],
        **extra,
    }


def settings(study: Study, stats: EngineStats, wall: float) -> list[tuple[str, str]]:
    """The 'How it was produced' rows."""
    c = stats.to_dict()
    memory = c.get("worker_memory_MiB") or {}
    return [
        ("study", study.name),
        ("kind", study.kind),
        ("scenario", study.scenario_source),
        ("base scenario hash", study.scenario.hash()),
        ("models", ", ".join(study.models)),
        ("cluster", _cluster(c)),
        ("dashboard", str(c.get("dashboard") or "none")),
        ("runs", f"{stats.computed} computed, {stats.reused} reused from rows/, {stats.failed} failed"),
        ("cluster start-up", f"{stats.startup_s:.2f} s"),
        ("wall time of the runs", f"{stats.wall_s:.1f} s"),
        ("sum of run times on the workers", f"{stats.task_s:.1f} s"),
        ("engine overhead per run", _ms(stats.overhead_per_run_s())),
        ("worker memory", ", ".join(f"{v:.0f} MiB" for v in memory.values()) or "n/a"),
        ("wall time in total", f"{wall:.1f} s"),
        ("row key", "SHA-256 of model, resolved scenario, the model's code version and the row code version"),
    ]


def _cluster(c: dict[str, Any]) -> str:
    if c["scheduler"] is None:
        return f"{c['address']}, not started (every row was stored)"
    return f"{c['address']} (scheduler {c['scheduler']}, {c['workers']} worker threads)"


def _ms(value: float) -> str:
    return "n/a" if math.isnan(value) else f"{1e3 * value:.2f} ms"


def overview(study: Study, runs: list[Run], rows: dict[str, dict[str, Any]]) -> Section:
    """What was varied, how many runs, which failed."""
    failed = [r for r in runs if r.key in rows and rows[r.key]["status"] != "ok"]
    params = Table(
        "Varied parameters.",
        ["key", "values / bounds"],
        [[p.key, _values(p.values) if p.values else f"[{p.low:g}, {p.high:g}]"] for p in study.parameters],
    )
    fixed = Table(
        "Fixed overrides of every run ([study.set]).", ["key", "value"], [[k, str(v)] for k, v in study.fixed.items()]
    )
    fails = Table(
        "Failed runs with the solver's message.",
        ["point", "model", "message"],
        [[_point(r), r.model, rows[r.key]["message"]] for r in failed[:200]],
    )
    intro = (
        f"{study.kind} study of scenario `{study.scenario_source}` with {', '.join(study.models)}: "
        f"{len({r.index for r in runs})} points, {len(runs)} runs, {len(failed)} failed. "
        "Metrics per run (runs.csv) are validation.metrics.run_metrics: raw and 20 Hz filtered sheave "
        "forces, dynamic factors, lift-off time, rocker angle, deflection under the cabin, cabin acceleration."
    )
    warnings = [f"{len(failed)} of {len(runs)} runs failed (table below)."] if failed else []
    tables = [params] + ([fixed] if study.fixed else []) + ([fails] if failed else [])
    return Section("overview", "1 The study", intro, tables=tables, warnings=warnings)


def _values(values: tuple[Any, ...]) -> str:
    return ", ".join(map(str, values)) if len(values) <= 8 else f"{values[0]} .. {values[-1]} ({len(values)} values)"


def _point(run: Run) -> str:
    return ", ".join(f"{k}={v:.5g}" if isinstance(v, float) else f"{k}={v}" for k, v in run.point)


def results(stage: Path, study: Study, runs: list[Run], rows: dict[str, dict[str, Any]]) -> list[Section]:
    """The figures section and, with two models at common points, the cross-check section."""
    by_model: dict[str, list[dict[str, Any]]] = {}
    for run in runs:
        if run.key in rows:
            by_model.setdefault(run.model, []).append(rows[run.key])
    main = study.models[0]
    refs: list[FigureRef] = []
    keys = [p.key for p in study.parameters]
    notes = ""
    if main in by_model and len(keys) == 1:
        marks = _marks(study, keys[0], by_model[main])
        refs.append(figures.response(stage, keys[0], by_model, marks, main))
        bif = figures.bifurcation(stage, keys[0], by_model[main], marks)
        refs += [bif] if bif else []
        notes = _marks_note(marks) if keys[0] == "cabin.speed" else ""
    elif main in by_model and len(keys) == 2 and study.kind == "grid":
        for model, model_rows in by_model.items():
            refs.append(
                figures.maps(
                    stage,
                    (keys[0], keys[1]),
                    (study.parameters[0].values, study.parameters[1].values),
                    model_rows,
                    model,
                )
            )
    elif main in by_model:
        refs += [figures.scatter(stage, keys, model_rows, model) for model, model_rows in by_model.items()]
    out = [
        Section(
            "results", "2 Results", "The metrics of every run against the varied parameters.", figures=refs, notes=notes
        )
    ]
    checks = cross_checks(runs, rows)
    if checks:
        out.append(
            Section(
                "cross-check",
                "3 Cross-check of the two models",
                "At every point both models ran, their metrics are held against each other with the "
                "agreement budgets of the validation (validation.tolerances).",
                checks=checks,
            )
        )
    return out


def _marks(study: Study, key: str, rows: list[dict[str, Any]]) -> list[Resonance]:
    if key != "cabin.speed" or not rows:
        return []
    speeds = [float(r["point"][key]) for r in rows]
    return resonances(study.scenario, min(speeds), max(speeds))


def _marks_note(marks: list[Resonance]) -> str:
    if not marks:
        return "No resonance speed lies in the range."
    lines = "\n".join(f"| {r.speed:.2f} | {r.mode} | {r.frequency:.3f} | {r.passage} | {r.length:g} |" for r in marks)
    return (
        "Resonance speeds v = d f: a passage of length d lasts one natural period 1/f. The frequencies are the "
        "eigenvalues of the linearised Galerkin system at its static equilibrium without the cabin "
        "(studies.resonance); the rocker's is the mode with the largest rocker share.\n\n"
        "| speed [m/s] | mode | f [Hz] | passage | d [m] |\n|---|---|---|---|---|\n" + lines
    )


def cross_checks(runs: list[Run], rows: dict[str, dict[str, Any]]) -> list[Check]:
    """Galerkin against multibody metrics at every point where both ran."""
    by_point: dict[int, dict[str, dict[str, Any]]] = {}
    for run in runs:
        row = rows.get(run.key)
        if row is not None and row["status"] == "ok":
            by_point.setdefault(run.index, {})[run.model] = row | {"label": _point(run)}
    checks = []
    for pair in by_point.values():
        if not {"galerkin", "mbs"} <= set(pair):
            continue
        a, b = pair["mbs"], pair["galerkin"]
        n = figures.sheaves([a])
        for pattern, tol in CROSS_CHECKED.items():
            for name in sorted({pattern.format(i=i) for i in range(1, n + 1)}):
                va, vb = figures._value(a, name), figures._value(b, name)
                if math.isfinite(va) and math.isfinite(vb):
                    checks.append(
                        relative(
                            "study",
                            f"{name}, {a['label']}",
                            "",
                            va,
                            vb,
                            tol,
                            "mbs (value) against galerkin (reference) at the same point",
                        )
                    )
    return checks


def html_page(stage: Path, sections: list[Section], meta: look.ReportMeta) -> str:
    """The self-contained page, rendered with the validation report's CSS, tables and Markdown subset."""
    checks = look.all_checks(sections)
    failed = sum(not c.passed for c in checks)
    verdict = (
        f"{failed} of {len(checks)} cross-checks outside tolerance"
        if failed
        else f"all {len(checks)} cross-checks within tolerance"
        if checks
        else "no cross-checks (one model)"
    )
    css = "pass" if not failed else "fail"
    parts = [
        f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(meta.title)}</title>"
        f"<style>{look.CSS}</style></head><body>",
        f"<h1>{html.escape(meta.title)}</h1>",
        f"<div class='verdict {css}'>{html.escape(verdict)}</div>",
    ]
    parts += [f"<div class='warning'>WARNING: {look._inline(w)}</div>" for s in sections for w in s.warnings]
    parts += [
        "<h2 class='first'>How it was produced</h2>",
        look._html_table(Table("Settings and provenance.", ["item", "value"], look._produced_rows(meta))),
    ]
    for s in sections:
        parts += [f"<h2>{html.escape(s.title)}</h2>", look.md_to_html(s.intro, look._embedder(stage))]
        for f in s.figures:
            data = f" Data: <code>{html.escape(f.csv.as_posix())}</code>" if f.csv else ""
            parts.append(
                f"<figure>{look._img(stage, f.png)}<figcaption>{look._inline(f.caption)}{data}</figcaption></figure>"
            )
        parts += [look._html_table(t) for t in s.tables]
        if s.checks:
            parts.append(
                look._html_table(
                    Table(f"Checks of {s.title}.", look.CHECK_HEADER, [look.check_cells(c) for c in s.checks]), True
                )
            )
        if s.notes:
            parts.append(look.md_to_html(s.notes, look._embedder(stage)))
    parts += [
        "<h3>Base scenario</h3>",
        f"<pre>{html.escape(json.dumps(meta.scenario, indent=1))}</pre>",
        "</body></html>",
    ]
    return "\n".join(parts)
