"""``ropeway bench``: wall time and real-time factor of the reference scenario.

Each row runs the reference scenario (static solve and the 5 s dynamic run)
with one model and one setting, ``--repeat`` times in this process after a
warm-up run, and prints the median of the wall times the models report
(static plus dynamic solve, no file writing). The Galerkin rows are followed by
the compiled "modal" steps against the numpy reference steps (their ratio,
run in turn) and the peak memory of a Galerkin reference run;
``--scaling`` adds the time and error per mode count
(ropeway_xcheck.bench_galerkin).
"""

from __future__ import annotations

import argparse
import statistics

from ropeway_spec.console import captured_stdout
from ropeway_spec.family import family
from ropeway_spec.scenario import load_scenario

#: (model, setting label, scenario overrides) per benchmark row.
BENCH_ROWS: list[tuple[str, str, list[str]]] = [
    ("galerkin", "128 modes, modal order 8 (default)", []),
    ("galerkin", "128 modes, modal order 8, numpy steps", ["galerkin.kernel=numpy"]),
    ("galerkin", "64 modes, modal order 8, h 4 ms", ["galerkin.modes=64"]),
    ("galerkin", "64 modes, DOP853 rtol 1e-6", ["galerkin.modes=64", "galerkin.solver=DOP853"]),
    ("galerkin", "64 modes, RK45 rtol 1e-6", ["galerkin.modes=64", "galerkin.solver=RK45"]),
    ("mbs", "200 elements, h 1e-3 (default)", []),
    ("mbs", "50 elements, h 1e-3", ["mbs.elements=50"]),
    ("mbs", "100 elements, h 1e-3", ["mbs.elements=100"]),
    ("mbs", "200 elements, h 5e-4", ["mbs.step=5e-4"]),
]


def _time_row(model: str, overrides: list[str], repeat: int) -> tuple[float, float, float]:
    """Median total, median static wall time and simulated duration of one row."""
    scenario = load_scenario("reference", overrides)
    module = family(model).load()
    totals, statics = [], []
    for _ in range(repeat + 1):  # the first run warms caches and imports
        with captured_stdout():
            result = module.simulate(scenario)
        totals.append(result.wall_time_s)
        statics.append(result.static.wall_time_s)
    return statistics.median(totals[1:]), statistics.median(statics[1:]), scenario.simulation.duration


def run_bench(args: argparse.Namespace) -> int:
    """Print one line per benchmark row, then the Galerkin kernel ratio, memory and scaling."""
    from ropeway_xcheck import bench_galerkin

    rss = bench_galerkin.peak_rss() if args.only in (None, "galerkin") else None  # first: a clean child maximum
    print(f"{'model':9} {'setting':44} {'static [s]':>10} {'total [s]':>10} {'x real time':>12}")
    for model, label, overrides in BENCH_ROWS:
        if args.only and model != args.only:
            continue
        total, static, duration = _time_row(model, overrides, max(1, args.repeat))
        print(f"{model:9} {label:44} {static:10.3f} {total:10.3f} {duration / total:12.1f}", flush=True)
    if rss is not None:
        bench_galerkin.kernel_gain(max(1, args.repeat))
        print(f"\nGalerkin reference run, peak resident memory of a fresh process: {rss:.0f} MB")
        if args.scaling:
            bench_galerkin.scaling(max(1, args.repeat))
    return 0
