"""The Python API of the validation: run one model, validate one scenario.

    from ropeway_spec.scenario import load_scenario
    from validation.api import run, validate

    result = run("galerkin", load_scenario("reference"))       # a DynamicResult
    static = run_static("mbs", load_scenario("level1"))        # a StaticResult
    report = validate(load_scenario("level3"), out="results/v")  # a Report
    report.passed, report.failed

The command line (``ropeway validate``, ``ropeway galerkin``) is a thin layer
over these two.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from types import ModuleType
from typing import Any

from ropeway_spec.errors import ScenarioError
from ropeway_spec.family import family
from ropeway_spec.results import DynamicResult, StaticResult
from ropeway_spec.scenario import Scenario, check_run
from validation import browser, validity
from validation import report as report_writer
from validation.building import build_aside, build_sections, section_pool
from validation.cache import RunCache, RunSpec
from validation.checks import Check
from validation.outputs import staged_output
from validation.provenance import provenance
from validation.runs import execute
from validation.sections import Section, convergence, dynamic, exact, liftoff, modelling, solvers, static
from validation.sections.context import MODELS, Context, quick

#: The scenario's sections in report order; each has plan(ctx) and build(ctx).
SECTIONS: tuple[ModuleType, ...] = (static, dynamic, liftoff, exact, convergence, solvers, modelling)


@dataclass(frozen=True)
class Report:
    """A finished validation: its sections and where the report was written."""

    sections: list[Section]
    out: Path
    validity: list[str] = field(default_factory=list)
    """Sentences of the results beyond a validity warning limit (validation.validity)."""

    @property
    def checks(self) -> list[Check]:
        """Every check of every section."""
        return report_writer.all_checks(self.sections)

    @property
    def failed(self) -> list[Check]:
        """The checks that failed."""
        return [c for c in self.checks if not c.passed]

    @property
    def passed(self) -> bool:
        """True when every check passed."""
        return not self.failed

    @property
    def warnings(self) -> list[str]:
        """The validity warnings, then the highlighted warnings of every section."""
        return [*self.validity, *(w for s in self.sections for w in s.warnings)]


def run(
    model: str, scenario: Scenario, progress: Callable[[float], None] | None = None, allow_large: bool = False
) -> DynamicResult:
    """One model family's dynamic run of a scenario (from its static equilibrium), in this process.

    ``progress`` is called with the simulated time now and then (s). The
    family's run rules and size limits are checked first (ScenarioError).
    """
    check_run(scenario, model, "dynamic", allow_large)
    result: DynamicResult = family(model).load().simulate(scenario, progress=progress)
    return result


def run_static(model: str, scenario: Scenario, allow_large: bool = False) -> StaticResult:
    """One model family's static equilibrium of a scenario, in this process (checked as ``run``)."""
    check_run(scenario, model, "static", allow_large)
    result: StaticResult = family(model).load().solve_static(scenario)
    return result


def workers() -> int:
    """Worker processes: one per core."""
    return max(1, os.cpu_count() or 1)


def validate(
    scenario: Scenario,
    out: str | Path,
    is_quick: bool = False,
    command_line: str = "",
    cache_dir: Path | None = None,
    extra_sections: Sequence[ModuleType] = (),
    n_workers: int | None = None,
    allow_large: bool = False,
    pdf: bool = False,
) -> Report:
    """Run both models on ``scenario``, compare, write the report into ``out``.

    ``extra_sections`` are appended after the scenario's own (the cable way).
    ``pdf``: also print report.pdf (A4) with headless Chromium; a missing
    browser is a ScenarioError before any run, a failed print an OutputError
    that leaves ``out`` as it was (its cache keeps the finished runs).
    A scenario the models refuse (run rules, size limits, or a model's own
    refusal) raises ScenarioError before anything is written; a result past a
    hard validity limit raises validity.InvalidResult, also writing nothing.
    The cache (default ``out/cache``) is carried over when ``out`` is replaced.
    """
    start = time.perf_counter()
    out = Path(out)
    if pdf:
        browser.require_chromium()
    settled = quick(scenario) if is_quick else scenario
    for model in MODELS:
        check_run(settled, model, "dynamic", allow_large)
    modules = (*SECTIONS, *extra_sections)
    with staged_output(out, keep=() if cache_dir else ("cache",)) as stage:
        cache = RunCache(cache_dir or out / "cache")
        ctx = Context(settled, is_quick, stage)
        describe = lambda s: s.label + _diff_label(s.scenario, settled)  # noqa: E731
        first = [static.spec(ctx, m, static.positions(ctx)[0]) for m in MODELS]  # cheap: refuse bad input early
        pool_size = n_workers or workers()
        ctx.records = execute(first, cache, pool_size, describe)
        _raise_bad_scenario(ctx, first)
        findings = _assess(ctx, first)
        specs = [s for module in modules for s in module.plan(ctx)]
        with section_pool(pool_size) as pool:
            pending = build_aside(pool, modules, settled, is_quick, stage)
            ctx.records = execute(specs, cache, pool_size, describe)
            _raise_bad_scenario(ctx, [ctx.dynamic_spec(m) for m in MODELS])
            findings += _assess(ctx, [ctx.dynamic_spec(m) for m in MODELS])
            run_wall = time.perf_counter() - start
            sections = build_sections(pool, modules, ctx, pending)
        meta = report_meta(
            f"Validation report: scenario {scenario.name}",
            command_line,
            settled,
            is_quick,
            ctx,
            run_wall,
            time.perf_counter() - start,
            cache,
        )
        meta.validity = validity.warnings(findings)
        report_writer.write(stage, sections, meta, pdf)
    return Report(sections, out, meta.validity)


def _assess(ctx: Context, specs: list[RunSpec]) -> list[validity.Finding]:
    """Validity findings of the runs that produced a result; InvalidResult past a hard limit."""
    findings = [f for spec in specs if (r := ctx.result(spec)) is not None for f in validity.assess(ctx.scenario, r)]
    validity.raise_if_hard(findings)
    return findings


def _raise_bad_scenario(ctx: Context, specs: list[RunSpec]) -> None:
    """A scenario the models cannot hold is bad input (exit 2), not a failed check."""
    for spec in specs:
        record = ctx.records.get(spec.key())
        if record is not None and isinstance(record.error, ScenarioError):
            raise record.error


def report_meta(
    title: str,
    command_line: str,
    scenario: Scenario | None,
    is_quick: bool,
    ctx: Context,
    run_wall: float,
    total_wall: float,
    cache: RunCache | None,
) -> report_writer.ReportMeta:
    """What produced a report: settings, runs, provenance."""
    records = list(ctx.records.values())
    notes = cache.notes if cache else []
    settings = [
        ("scenario", scenario.name if scenario else "(several)"),
        ("scenario hash", scenario.hash() if scenario else ""),
        ("mode", "--quick (coarse settings, a smoke check)" if is_quick else "full validation"),
        ("runs", f"{len(records)} ({sum(r.cached for r in records)} reused from the cache)"),
        ("cache", str(cache.folder) if cache and cache.folder else "none"),
        (
            "cache key",
            "SHA-256 of model, run kind, resolved scenario and the model's code version "
            "(hash of the sources a run executes and numpy/scipy/exudyn/numba versions)",
        ),
        ("worker processes", str(workers())),
        ("wall time of the runs", f"{run_wall:.1f} s"),
        ("wall time in total", f"{total_wall:.1f} s"),
        ("sum of model solve times", f"{sum(r.wall_time_s for r in records):.1f} s"),
    ]
    settings += [("cache problems", " ".join(notes))] if notes else []
    runs = [
        [
            r.spec.label + _diff_label(r.spec.scenario, scenario),
            r.spec.key()[:10],
            "yes" if r.cached else "no",
            f"{r.wall_time_s:.3f}",
            "ok" if r.result is not None else f"FAILED: {ctx.error(r.spec)}",
        ]
        for r in records
    ]
    return report_writer.ReportMeta(
        title,
        command_line,
        datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S UTC"),
        provenance(),
        settings,
        scenario.to_dict() if scenario else {},
        runs,
    )


def _diff_label(s: Scenario, base: Scenario | None) -> str:
    """The settings in which a run's scenario differs from the validated one."""
    if base is None or s.name != base.name:
        return ""
    a, b = _flat(s.to_dict()), _flat(base.to_dict())
    changed = [f"{k}={a[k]}" for k in a if a[k] != b.get(k)]
    return f" [{', '.join(changed)}]" if changed else ""


def _flat(data: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in data.items():
        if isinstance(v, dict):
            out |= _flat(v, f"{prefix}{k}.")
        else:
            out[f"{prefix}{k}"] = v
    return out
