"""``ropeway study STUDY [--address ADDR] [--workers N] [--out DIR] [--save-series]``.

Exit codes: 0 the study finished (failed runs are rows of the table), 1 the
cluster went away (the finished rows stay; the same command resumes), 2 bad
input (nothing written), 130 interrupted by Ctrl-C (the finished rows stay).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

from studies import design
from studies.engine import ClusterError, Engine, check_address
from studies.spec import Study, load_study
from studies.store import RowStore, atomic_write, runs_csv


def default_out(study: Study) -> Path:
    """results/study-<name>."""
    return Path("results") / f"study-{study.name}"


def run_study(args: Any, command_line: str) -> int:
    """The ``ropeway study`` command (ScenarioError propagates: exit 2)."""
    study = load_study(args.study)
    out = Path(args.out) if args.out else default_out(study)
    if args.workers is not None and args.workers < 1:
        from ropeway_spec.errors import ScenarioError

        raise ScenarioError(f"--workers: must be >= 1, got {args.workers}")
    plan = _planner(study)
    prepared = plan.prepare(study)  # every point resolved and checked before anything runs
    if args.address:
        check_address(args.address)
    store = RowStore(out / "rows")
    start = time.perf_counter()
    try:
        with Engine(store, args.address, args.workers, label=f"study {study.name}") as engine:
            try:
                outcome = plan.execute(study, prepared, engine, out / "series" if args.save_series else None)
            finally:
                _partial_table(study, out, store)
    except KeyboardInterrupt:
        print(
            f"ropeway: study interrupted; finished runs are kept in {out / 'rows'}; run the same command to resume",
            file=sys.stderr,
        )
        return 130
    except ClusterError as exc:
        print(f"ropeway: cluster failed: {exc}", file=sys.stderr)
        return 1
    plan.write(study, outcome, out, engine.stats, command_line, time.perf_counter() - start)
    stats = engine.stats
    print(
        f"study {study.name}: {stats.computed} runs computed, {stats.reused} reused, {stats.failed} failed; "
        f"{out / 'study.html'}"
    )
    return 0


def _planner(study: Study) -> Any:
    if study.kind == "optimise":
        from studies import optimise

        return optimise
    if study.kind == "fit":
        from studies import fit

        return fit
    from studies import sweep

    return sweep


def _partial_table(study: Study, out: Path, store: RowStore) -> None:
    """runs.csv of the rows finished so far (for an interrupted or failed study; complete ones rewrite it)."""
    if not store.folder.exists():
        return
    from studies import sweep

    if study.kind in ("grid", "sample"):
        runs = design.runs(study)
        rows = {r.key: row for r in runs if (row := store.load(r.key)) is not None}
        atomic_write(out / "runs.csv", runs_csv(runs, rows, sweep.parameter_keys(study)))
