"""``ropeway cableway --study NAME``: the cable-way studies through the studies engine.

Each case of the study (cableway.params.study) is one job of studies.engine,
run on a local cluster (or an existing one, ``--address``) like every study;
its row (the whole result, studies.task) is stored in ``DIR/rows`` as it
finishes, so the same command after a kill computes only the missing cases.
The files are the ones the command has always written (cableway.command):
one CSV per case, ``<study>.png`` and ``summary.json``, moved into place
together; ``rows/`` stays beside them. A case that fails is exit 1 with the
solver's message (its row is kept: the same command reports it again).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

from cableway.command import check_sizes, default_out, plot_study, study_summary
from cableway.params import Cableway, Study, load_cableway, study
from cableway.result import CablewayResult
from ropeway_spec.errors import ScenarioError, SolverError
from studies.design import Keyed
from studies.engine import ClusterError, Engine, check_address
from studies.store import RowStore
from validation.outputs import check_out, staged_output, write_csv, write_json


@dataclass(frozen=True)
class CaseRun(Keyed):
    """One case of a cable-way study as a job of the engine (studies.design.Job): point (("case", label),),
    model "cableway-ode" or "cableway-mbs"."""

    scenario: Cableway

    @property
    def cost(self) -> float:
        """Simulated time, s (the cases of a study differ in their parameters, not their size)."""
        return self.scenario.duration

    def short(self) -> Cableway:
        """The case cut to a few output steps (a worker's warm-up run)."""
        c = self.scenario
        return c.replace(duration=min(c.duration, 4 * c.output_step))


def case_runs(plan: Study, model: str) -> list[CaseRun]:
    """The engine's jobs of a study, in case order (``model``: "ode" or "mbs")."""
    return [CaseRun(i, (("case", c.label),), f"cableway-{model}", c.cableway) for i, c in enumerate(plan.cases)]


def results(plan: Study, model: str, engine: Engine) -> list[CablewayResult]:
    """Every case's result in order, computed (or reused from the row store) by ``engine``.

    Raises SolverError naming the case when a case failed.
    """
    runs = case_runs(plan, model)
    rows = engine.rows(runs)
    found = []
    for case, run in zip(plan.cases, runs):
        row = rows[run.key]
        if row["status"] != "ok":
            raise SolverError(f"study {plan.name}, {case.label}: {row['message']}")
        found.append(CablewayResult.from_dict(row["result"]))
    return found


def run_cableway_study(args: argparse.Namespace, command_line: str) -> int:
    """The ``ropeway cableway --study NAME`` command (exit codes as ``ropeway study``; ScenarioError: exit 2).

    Everything is checked before the cluster starts: parameters, study name,
    sizes, output folder, ``--workers`` and ``--address``.
    """
    cableway = load_cableway(args.file, args.overrides)
    out = Path(args.out or default_out(args.model, args.study))
    plan = study(args.study, cableway, args.model)
    check_sizes([c.cableway for c in plan.cases], args.model, args.allow_large)
    check_out(out)
    if args.workers is not None and args.workers < 1:
        raise ScenarioError(f"--workers: must be >= 1, got {args.workers}")
    if args.address:
        check_address(args.address)
    try:
        with Engine(RowStore(out / "rows"), args.address, args.workers, label=f"cableway {plan.name}") as engine:
            found = results(plan, args.model, engine)
    except KeyboardInterrupt:
        print(f"ropeway: study interrupted; finished cases are kept in {out / 'rows'}", file=sys.stderr)
        return 130
    except ClusterError as exc:
        print(f"ropeway: cluster failed: {exc}", file=sys.stderr)
        return 1
    write(plan, found, out, args.model, command_line)
    print(f"cableway {args.model}: study {plan.name} ({len(plan.cases)} runs) -> {out}")
    return 0


def write(plan: Study, found: list[CablewayResult], out: Path, model: str, command_line: str) -> None:
    """One CSV per case, the study's figure and summary.json, moved into place together (rows/ kept)."""
    with staged_output(out, keep=("rows",)) as stage:
        for case, result in zip(plan.cases, found):
            write_csv(stage / f"{case.stem}.csv", result.columns())
        plot_study(plan, found).savefig(stage / f"{plan.name}.png", dpi=110)
        write_json(stage / "summary.json", study_summary(plan, found, model, command_line))
