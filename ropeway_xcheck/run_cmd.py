"""``ropeway galerkin`` and ``ropeway mbs``: load, check, solve, check the result, write."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ropeway_spec.console import captured_stdout
from ropeway_spec.scenario import check_run, load_scenario


def default_out(command: str, scenario_name: str) -> Path:
    """Default output folder of a command for a scenario (the name is one checked path part)."""
    return Path("results") / f"{command}-{scenario_name}"


def run_model(args: argparse.Namespace, command_line: str) -> int:
    """Run one model family on one scenario and write its files.

    Everything the input decides (scenario, run rules, sizes, the output
    folder) is checked before the solver modules are even imported, so an
    oversized run is refused at once.
    """
    scenario = load_scenario(args.scenario, args.overrides)
    check_run(scenario, args.command, "static" if args.static else "dynamic", args.allow_large)
    from validation import validity  # heavy imports only for a run that will happen
    from validation.api import run, run_static
    from validation.outputs import check_out, write_run
    from validation.progress import time_progress

    out = args.out or default_out(args.command, scenario.name)
    check_out(out)
    with captured_stdout(enabled=not args.verbose) as log:
        if args.static:
            static, dynamic = run_static(args.command, scenario, allow_large=args.allow_large), None
        else:
            with time_progress(scenario.simulation.duration, f"{args.command} {scenario.name}") as update:
                dynamic = run(args.command, scenario, progress=update, allow_large=args.allow_large)
            static = dynamic.static
    findings = validity.assess(scenario, static) + (validity.assess(scenario, dynamic) if dynamic else [])
    validity.raise_if_hard(findings)
    warnings = validity.warnings(findings)
    write_run(
        out,
        scenario,
        static,
        dynamic,
        command_line,
        figures=not args.no_figures,
        log_text=None if args.verbose else "".join(log),
        warnings=warnings,
    )
    for sentence in warnings:
        print(f"WARNING {sentence}", file=sys.stderr)
    print(
        f"{args.command}: {scenario.name} -> {out} (max static sag {static.max_sag:.4f} m, "
        f"wall time {(dynamic or static).wall_time_s:.3f} s)"
    )
    return 0
