"""``ropeway validate [SCENARIO | cableway | all]``: run both models, compare, report.

Exit status 0 when every check passes, 1 when any fails (or a run of the
scenario itself failed), 2 for bad input (raised before anything is written).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from datetime import datetime, timezone
from pathlib import Path

from validation import report
from validation.cache import RunCache
from validation.errors import ScenarioError
from validation.outputs import staged_output
from validation.provenance import provenance
from validation.runs import execute
from validation.scenario import Scenario, builtin_names, load_scenario
from validation.sections import Section
from validation.sections import cableway, convergence, dynamic, exact, liftoff, modelling, solvers, static
from validation.sections.context import MODELS, Context, quick

#: The scenario sections in report order (section 8, the cable way, is added separately).
SECTIONS = (static, dynamic, liftoff, exact, convergence, solvers, modelling)


def default_out(target: str) -> Path:
    """Default output folder of ``ropeway validate TARGET``."""
    return Path("results") / f"validate-{target}"


def workers() -> int:
    """Worker processes: one per core."""
    return max(1, os.cpu_count() or 1)


def run_validate(args: argparse.Namespace, command_line: str) -> int:
    """Validate a scenario, the cable way, or everything; returns the exit status."""
    target = args.scenario or "reference"
    out = Path(args.out) if args.out else default_out(Path(target).stem if target.endswith(".toml") else target)
    if target == "cableway":
        if args.overrides:
            raise ScenarioError("--set: the cable-way validation takes no scenario overrides")
        return _finish(validate_cableway(out, args.quick, command_line), out)
    if target == "all":
        if args.overrides:
            raise ScenarioError("--set: 'validate all' runs the built-in scenarios as they are")
        return _finish(validate_all(out, args.quick, command_line), out)
    scenario = load_scenario(target, args.overrides)  # bad input fails here, before any file exists
    return _finish(validate_scenario(scenario, out, args.quick, command_line), out)


def _finish(sections: list[Section], out: Path) -> int:
    checks = report.all_checks(sections)
    failed = [c for c in checks if not c.passed]
    for c in failed:
        print(f"FAIL [{c.section}] {c.name}: difference {c.difference:.4g} > tolerance {c.tolerance:.4g}")
    for w in (w for s in sections for w in s.warnings):
        print(f"WARNING {w}")
    print(f"validate: {len(checks) - len(failed)} of {len(checks)} checks passed -> {out / 'report.html'}")
    return 1 if failed else 0


def validate_scenario(scenario: Scenario, out: Path, is_quick: bool, command_line: str,
                      cache_dir: Path | None = None, with_cableway: bool = True,
                      n_workers: int | None = None) -> list[Section]:
    """Run, compare and report one scenario into ``out``; returns the sections."""
    start = time.perf_counter()
    cache = RunCache(cache_dir or out / "cache")
    settled = quick(scenario) if is_quick else scenario
    with staged_output(out) as stage:
        ctx = Context(settled, is_quick, stage)
        describe = lambda s: s.label + _diff_label(s.scenario, settled)  # noqa: E731
        first = [static.spec(ctx, m, settled.cabin.position) for m in MODELS]  # cheap: refuse bad input early
        ctx.records = execute(first, cache, n_workers or workers(), describe)
        _raise_bad_scenario(ctx, first)
        specs = [s for module in SECTIONS for s in module.plan(ctx)]
        ctx.records = execute(specs, cache, n_workers or workers(), describe)
        _raise_bad_scenario(ctx, [dynamic.spec(ctx, m) for m in MODELS])
        run_wall = time.perf_counter() - start
        sections = build_sections(ctx)
        if with_cableway and cableway.available():
            sections.append(cableway.build(ctx))
        meta = _meta(f"Validation report: scenario {scenario.name}", command_line, settled, is_quick, ctx,
                     run_wall, time.perf_counter() - start, cache)
        report.write(stage, sections, meta)
    return sections


def build_sections(ctx: Context) -> list[Section]:
    """Sections 1 to 7 from the finished runs."""
    notes = convergence.force_notes(ctx)
    return [dynamic.build(ctx, notes) if module is dynamic else module.build(ctx) for module in SECTIONS]


def _raise_bad_scenario(ctx: Context, specs: list) -> None:
    """A scenario the models cannot hold is bad input (exit 2), not a failed check."""
    for spec in specs:
        error = ctx.error(spec) if ctx.result(spec) is None else ""
        if error.startswith("ScenarioError"):
            raise ScenarioError(error.split(": ", 1)[1])


def validate_cableway(out: Path, is_quick: bool, command_line: str) -> list[Section]:
    """Only section 8, the cable-way cabin."""
    start = time.perf_counter()
    with staged_output(out) as stage:
        ctx = Context(load_scenario("reference"), is_quick, stage)
        sections = [cableway.build(ctx)]
        meta = _meta("Validation report: cable-way cabin", command_line, None, is_quick, ctx, 0.0,
                     time.perf_counter() - start, None)
        report.write(stage, sections, meta)
    return sections


def validate_all(out: Path, is_quick: bool, command_line: str) -> list[Section]:
    """Every built-in scenario (each in its own folder) plus the cable way; an index report on top."""
    start = time.perf_counter()
    index = []
    for name in builtin_names():
        sections = validate_scenario(load_scenario(name), out / name, is_quick, command_line,
                                     cache_dir=out / "cache", with_cableway=False)
        index.append(_summary_section(name, sections))
    if cableway.available():
        index.append(_summary_section("cableway", validate_cableway(out / "cableway", is_quick, command_line)))
    ctx = Context(load_scenario("reference"), is_quick, out)
    meta = _meta("Validation report: all built-in scenarios", command_line, None, is_quick, ctx, 0.0,
                 time.perf_counter() - start, None)
    report.write(out, index, meta)
    return index


def _summary_section(name: str, sections: list[Section]) -> Section:
    checks = [dataclasses.replace(c, section=f"{name}/{c.section}") for c in report.all_checks(sections)]
    return Section(name, name, intro=f"Full report: `{name}/report.html` (and `report.md`, `metrics.json`).",
                   checks=checks, warnings=[f"{name}: {w}" for s in sections for w in s.warnings])


def _meta(title: str, command_line: str, scenario: Scenario | None, is_quick: bool, ctx: Context,
          run_wall: float, total_wall: float, cache: RunCache | None) -> report.ReportMeta:
    records = list(ctx.records.values())
    settings = [("scenario", scenario.name if scenario else "(several)"),
                ("scenario hash", scenario.hash() if scenario else ""),
                ("mode", "--quick (coarse settings, a smoke check)" if is_quick else "full validation"),
                ("runs", f"{len(records)} ({sum(r.cached for r in records)} reused from the cache)"),
                ("cache", str(cache.folder) if cache and cache.folder else "none"),
                ("cache key", "SHA-256 of model, run kind, resolved scenario and the model's code version "
                              "(hash of its sources, the contract modules and numpy/scipy/exudyn versions)"),
                ("worker processes", str(workers())),
                ("wall time of the runs", f"{run_wall:.1f} s"),
                ("wall time in total", f"{total_wall:.1f} s"),
                ("sum of model solve times", f"{sum(r.wall_time_s for r in records):.1f} s")]
    runs = [[r.spec.label + _diff_label(r.spec.scenario, scenario), r.spec.key()[:10], "yes" if r.cached else "no",
             f"{r.wall_time_s:.3f}", "ok" if r.result is not None else f"FAILED: {r.error}"] for r in records]
    return report.ReportMeta(title, command_line, datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC"),
                             provenance(), settings, scenario.to_dict() if scenario else {}, runs)


def _diff_label(s: Scenario, base: Scenario | None) -> str:
    """The settings in which a run's scenario differs from the validated one."""
    if base is None or s.name != base.name:
        return ""
    a, b = _flat(s.to_dict()), _flat(base.to_dict())
    changed = [f"{k}={a[k]}" for k in a if a[k] != b.get(k)]
    return f" [{', '.join(changed)}]" if changed else ""


def _flat(data: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in data.items():
        if isinstance(v, dict):
            out |= _flat(v, f"{prefix}{k}.")
        else:
            out[f"{prefix}{k}"] = v
    return out
