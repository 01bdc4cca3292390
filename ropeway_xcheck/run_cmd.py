"""``ropeway galerkin`` and ``ropeway mbs``: load, solve, write."""

from __future__ import annotations

import argparse
from pathlib import Path

from ropeway_spec.console import captured_stdout
from validation.progress import time_progress
from validation.api import run, run_static
from validation.outputs import write_run
from ropeway_spec.scenario import load_scenario


def default_out(command: str, scenario_name: str) -> Path:
    """Default output folder of a command for a scenario."""
    return Path("results") / f"{command}-{scenario_name}"


def run_model(args: argparse.Namespace, command_line: str) -> int:
    """Run one model family on one scenario and write its files."""
    scenario = load_scenario(args.scenario, args.overrides)
    with captured_stdout(enabled=not args.verbose) as log:
        if args.static:
            static, dynamic = run_static(args.command, scenario), None
        else:
            with time_progress(scenario.simulation.duration, f"{args.command} {scenario.name}") as update:
                dynamic = run(args.command, scenario, progress=update)
            static = dynamic.static
    out = args.out or default_out(args.command, scenario.name)
    write_run(out, scenario, static, dynamic, command_line,
              figures=not args.no_figures, log_text=None if args.verbose else "".join(log))
    print(f"{args.command}: {scenario.name} -> {out} (max static sag {static.max_sag:.4f} m, "
          f"wall time {(dynamic or static).wall_time_s:.3f} s)")
    return 0
