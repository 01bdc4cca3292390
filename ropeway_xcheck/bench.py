"""``ropeway bench``: wall time and real-time factor of the reference scenario.

Each row runs the reference scenario (static solve and the 5 s dynamic run)
with one model and one setting, ``--repeat`` times in this process after a
warm-up run, and prints the median of the wall times the models report
(static plus dynamic solve, no file writing). A row with a baseline (the
same model with its earlier settings) is timed in alternation with it, run
by run, and prints the ratio of the two medians: the machine's speed may
drift, the ratio stays meaningful. Last, the peak resident memory of one
reference run of each model, each in a fresh process.
The Galerkin rows are followed by the compiled "modal" steps against the numpy
reference steps (their ratio, run in turn) and by the default against the plain
RK45 series (ratio and errors); ``--scaling`` adds the time and
error per mode count (ropeway_xcheck.bench_galerkin). ``--study`` times the
studies engine's overhead per run instead (ropeway_xcheck.bench_study).
"""

from __future__ import annotations

import argparse
import multiprocessing
import resource
import statistics
import sys

from ropeway_spec.console import captured_stdout
from ropeway_spec.family import family
from ropeway_spec.scenario import load_scenario

#: The multibody settings before the speed-up (per-element loads and nodal
#: dampers, sensors stored at every step, contacts within 1.5 m, Newton
#: tolerance 1e-4, a new Jacobian below contractivity 0.5, a fresh sparse
#: pattern per factorisation): the baseline of the default row.
MBS_EARLIER = [
    "mbs.distributed_forces=per_element",
    "mbs.store_every_step=true",
    "mbs.contact_range=1.5",
    "mbs.newton_rtol=1e-4",
    "mbs.jacobian_contractivity=0.5",
    "mbs.reuse_pattern=false",
]

#: The solve_ivp right-hand side in numpy (RopeSystem.rhs): the baseline of its compiled row.
GALERKIN_NUMPY_RHS = ["galerkin.solver=DOP853", "galerkin.kernel=numpy"]

#: (model, setting label, scenario overrides, baseline overrides or None) per row.
BENCH_ROWS: list[tuple[str, str, list[str], list[str] | None]] = [
    ("galerkin", "128 modes, modal order 8 (default)", [], None),
    ("galerkin", "128 modes, modal order 8, numpy steps", ["galerkin.kernel=numpy"], None),
    ("galerkin", "64 modes, modal order 8, h 4 ms", ["galerkin.modes=64"], None),
    ("galerkin", "64 modes, DOP853 rtol 1e-6", ["galerkin.modes=64", "galerkin.solver=DOP853"], None),
    ("galerkin", "64 modes, RK45 rtol 1e-6", ["galerkin.modes=64", "galerkin.solver=RK45"], None),
    # the solve_ivp methods' compiled right-hand side (galerkin.rhs_kernel) against RopeSystem.rhs
    ("galerkin", "128 modes, DOP853, compiled right-hand side", ["galerkin.solver=DOP853"], GALERKIN_NUMPY_RHS),
    ("mbs", "200 elements, h 1e-3 (default)", [], MBS_EARLIER),
    ("mbs", "50 elements, h 1e-3", ["mbs.elements=50"], None),
    ("mbs", "100 elements, h 1e-3", ["mbs.elements=100"], None),
    ("mbs", "200 elements, h 5e-4", ["mbs.step=5e-4"], None),
]


def _timed_run(module, scenario) -> tuple[float, float]:
    """Total and static wall time of one run, s."""
    with captured_stdout():
        result = module.simulate(scenario)
    return result.wall_time_s, result.static.wall_time_s


def _time_row(
    model: str, overrides: list[str], baseline: list[str] | None, repeat: int
) -> tuple[float, float, float | None, float]:
    """Median total and static wall time of a row, the median total of its
    baseline (None without one; runs alternate row, baseline, row, ...), and
    the simulated duration, s."""
    module = family(model).load()
    scenarios = [load_scenario("reference", overrides)]
    if baseline is not None:
        scenarios.append(load_scenario("reference", baseline))
    times: list[list[tuple[float, float]]] = [[] for _ in scenarios]
    for _ in range(repeat + 1):  # the first round warms caches and imports
        for k, scenario in enumerate(scenarios):
            times[k].append(_timed_run(module, scenario))
    totals = [statistics.median(t for t, _ in row[1:]) for row in times]
    static = statistics.median(s for _, s in times[0][1:])
    return totals[0], static, (totals[1] if baseline is not None else None), scenarios[0].simulation.duration


def own_peak_rss_mb() -> float:
    """This process's own peak resident set size, MB: VmHWM of /proc/self/status, the
    high-water mark of its address space since its exec.

    Not ru_maxrss: Linux carries that over fork and execve, so a process started
    from a large one reports at least its parent's size (the bench, grown to
    495 MB by its timed rows, gave 495 MB for both models' runs). ru_maxrss
    only where /proc is not there (kB on Linux, bytes on macOS)."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return float(line.split()[1]) / 1024.0  # kB
    except OSError:
        pass
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024.0**2 if sys.platform == "darwin" else 1024.0)


def _measured_in_child(queue, target, args) -> None:  # runs in a fresh process
    target(*args)
    queue.put(own_peak_rss_mb())


def peak_rss_in_fresh_process(target, *args) -> float:
    """Peak resident set size of ``target(*args)`` run in a fresh interpreter
    (spawned; imports included), MB."""
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    process = context.Process(target=_measured_in_child, args=(queue, target, args))
    process.start()
    value = float(queue.get())
    process.join()
    return value


def _reference_run(model: str) -> None:
    with captured_stdout():
        family(model).load().simulate(load_scenario("reference"))


def peak_rss_mb(model: str) -> float:
    """Peak resident set size of one reference run of ``model`` in a fresh
    process (imports included), MB."""
    return peak_rss_in_fresh_process(_reference_run, model)


def run_bench(args: argparse.Namespace) -> int:
    """Print one line per benchmark row, the peak memory per model, the Galerkin kernel ratio and scaling."""
    from ropeway_xcheck import bench_galerkin

    repeat = max(1, args.repeat)
    if args.study:
        from ropeway_xcheck import bench_study

        bench_study.study_overhead(repeat)
        return 0
    print(
        f"{'model':9} {'setting':44} {'static [s]':>10} {'total [s]':>10} {'x real time':>12} "
        f"{'earlier [s]':>11} {'speed-up':>9}"
    )
    models = []
    for model, label, overrides, baseline in BENCH_ROWS:
        if args.only and model != args.only:
            continue
        models += [] if model in models else [model]
        total, static, earlier, duration = _time_row(model, overrides, baseline, repeat)
        tail = f" {earlier:11.3f} {earlier / total:8.2f}x" if earlier is not None else ""
        print(f"{model:9} {label:44} {static:10.3f} {total:10.3f} {duration / total:12.2f}{tail}", flush=True)
    if baseline_rows := [r for r in BENCH_ROWS if r[3] is not None and (not args.only or r[0] == args.only)]:
        print("earlier: " + "; ".join(f"{m} {' '.join(b or [])}" for m, _, _, b in baseline_rows))
    for model in models:
        print(f"peak RSS of one reference run, {model}: {peak_rss_mb(model):.0f} MB", flush=True)
    if args.only in (None, "galerkin"):
        bench_galerkin.kernel_gain(repeat)
        bench_galerkin.plain_gain(repeat)
        if args.scaling:
            bench_galerkin.scaling(repeat)
    return 0
