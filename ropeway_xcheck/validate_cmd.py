"""``ropeway validate [SCENARIO | cableway | all]``: run both models, compare, report.

Exit status 0 when every check passes, 1 when any fails (or a run of the
scenario itself failed), 2 for bad input (raised before anything is written).
The input (scenario, run rules, sizes, output folder) is checked before the
comparison code is imported, so bad input is refused at once.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path
from typing import TYPE_CHECKING

from ropeway_spec.errors import ScenarioError
from ropeway_spec.family import families
from ropeway_spec.scenario import Scenario, builtin_names, check_run, load_scenario
from validation.browser import require_chromium

if TYPE_CHECKING:
    from validation.api import Report
    from validation.sections import Section
    from validation.sections.context import Context


def default_out(target: str) -> Path:
    """Default output folder of ``ropeway validate TARGET``."""
    return Path("results") / f"validate-{target}"


def run_validate(args: argparse.Namespace, command_line: str) -> int:
    """Validate a scenario, the cable way, or everything; returns the exit status."""
    target = args.scenario or "reference"
    out = Path(args.out) if args.out else default_out(Path(target).stem if target.endswith(".toml") else target)
    if args.pdf:
        require_chromium()  # before any run: the PDF is printed at the end
    if target in ("cableway", "all") and args.overrides:
        what = (
            "the cable-way validation takes no scenario overrides"
            if target == "cableway"
            else "'validate all' runs the built-in scenarios as they are"
        )
        raise ScenarioError(f"--set: {what}")
    if target == "cableway":
        _check_out(out)
        return _finish(validate_cableway(out, args.quick, command_line, args.pdf))
    if target == "all":
        _check_out(out)
        return _finish(validate_all(out, args.quick, command_line, args.allow_large, args.pdf))
    scenario = load_scenario(target, args.overrides)  # bad input fails here, before any file exists
    _check_runs(scenario, args.quick, args.allow_large)
    _check_out(out)
    from cableway import section as cableway_section
    from validation.api import validate

    return _finish(
        validate(
            scenario,
            out,
            args.quick,
            command_line,
            extra_sections=(cableway_section, *scenario_sections(scenario)),
            allow_large=args.allow_large,
            pdf=args.pdf,
        )
    )


def scenario_sections(scenario: Scenario) -> tuple:
    """The report sections only some scenarios have: a carriage's limiting case, the cable way (section 8)."""
    from cableway import limit_section

    return (limit_section,) if limit_section.applies(scenario) else ()


def _check_out(out: Path) -> None:
    """File-system faults of --out are bad input, found before any solving."""
    from validation.outputs import check_out  # numpy: only after the scenario's own checks

    check_out(out)


def _check_runs(scenario: Scenario, is_quick: bool, allow_large: bool) -> None:
    """Both families' run rules and size limits on the scenario as it will run (validate checks again)."""
    settled = scenario
    if is_quick:
        from validation.sections.context import quick

        settled = quick(scenario)
    for model in families("ropeway"):
        check_run(settled, model, "dynamic", allow_large)


def _finish(result: Report) -> int:
    checks, failed = result.checks, result.failed
    for c in failed:
        print(f"FAIL [{c.section}] {c.name}: difference {c.difference:.4g} > tolerance {c.tolerance:.4g}")
    for w in result.warnings:
        print(f"WARNING {w}")
    pdf = " and report.pdf" if (result.out / "report.pdf").exists() else ""
    print(f"validate: {len(checks) - len(failed)} of {len(checks)} checks passed -> {result.out / 'report.html'}{pdf}")
    return 0 if result.passed else 1


def validate_cableway(out: Path, is_quick: bool, command_line: str, pdf: bool = False) -> Report:
    """Only section 8, the cable-way cabin (``pdf``: also report.pdf)."""
    from cableway import section as cableway_section
    from validation.api import Report
    from validation.outputs import staged_output
    from validation.sections.context import Context

    start = time.perf_counter()
    with staged_output(out) as stage:
        ctx = Context(load_scenario("reference"), is_quick, stage)
        sections = [cableway_section.build(ctx)]
        _write_report(stage, "Validation report: cable-way cabin", sections, ctx, command_line, start, pdf)
    return Report(sections, out)


def validate_all(out: Path, is_quick: bool, command_line: str, allow_large: bool = False, pdf: bool = False) -> Report:
    """Every built-in scenario (each in its own folder) plus the cable way; an index report on top.

    ``pdf``: every report.html gets its report.pdf.

    The whole folder is staged and replaces ``out`` at the end; the shared
    cache ``out/cache`` is carried over.
    """
    from validation.api import Report, validate
    from validation.outputs import staged_output
    from validation.sections.context import Context

    start = time.perf_counter()
    index = []
    cache_dir = Path(out).resolve() / "cache"
    with staged_output(out, keep=("cache",)) as stage:
        for name in builtin_names():
            done = validate(
                load_scenario(name),
                stage / name,
                is_quick,
                command_line,
                extra_sections=scenario_sections(load_scenario(name)),
                cache_dir=cache_dir,
                allow_large=allow_large,
                pdf=pdf,
            )
            index.append(_summary_section(name, done))
        cableway = validate_cableway(stage / "cableway", is_quick, command_line, pdf)
        index.append(_summary_section("cableway", cableway))
        ctx = Context(load_scenario("reference"), is_quick, stage)
        _write_report(stage, "Validation report: all built-in scenarios", index, ctx, command_line, start, pdf)
    return Report(index, out)


def _summary_section(name: str, done: Report) -> Section:
    from validation.sections import Section

    checks = [dataclasses.replace(c, section=f"{name}/{c.section}") for c in done.checks]
    return Section(
        name,
        name,
        intro=f"Full report: `{name}/report.html` (and `report.md`, `metrics.json`).",
        checks=checks,
        warnings=[f"{name}: {w}" for w in done.warnings],
    )


def _write_report(
    stage: Path, title: str, sections: list[Section], ctx: Context, command_line: str, start: float, pdf: bool
) -> None:
    """A report of ``sections`` without runs of its own (no scenario, no cache), timed from ``start``."""
    from validation import report
    from validation.api import report_meta

    meta = report_meta(title, command_line, None, ctx.quick, ctx, 0.0, time.perf_counter() - start, None)
    report.write(stage, sections, meta, pdf)
