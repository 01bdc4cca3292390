"""The ``ropeway`` command line: argument parsing and exit codes only.

Exit codes: 0 success, 1 a solver failed, a validation check failed, a
result left the models' validity or an output could not be written (the
PDF), 2 bad input (the one-line message names the key or path and the
problem), 128 + the signal number when interrupted:
130 for SIGINT (Ctrl-C), 143 for SIGTERM, 129 for SIGHUP. SIGTERM and SIGHUP
end a run the way Ctrl-C does, so staged output is cleaned up.
"""

from __future__ import annotations

import argparse
import contextlib
import shlex
import signal
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from types import FrameType

from ropeway_spec.errors import OutputError, ScenarioError, SolverError
from ropeway_spec.family import families

#: The --model names of ``ropeway cableway``: the cable way's rows of the family table.
CABLEWAY_MODELS = tuple(name.removeprefix("cableway-") for name in families("cableway"))

#: The signals that interrupt a run (SIGHUP only where the system has it).
INTERRUPTS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))
#: Delay before a signal that arrived inside a finaliser is delivered again, s.
REDELIVER_S = 0.05


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one dotted scenario key, e.g. --set cabin.mass=800",
    )
    parser.add_argument("--out", type=Path, default=None, metavar="DIR", help="output folder")
    parser.add_argument(
        "--allow-large",
        action="store_true",
        help="run even when the size estimate is above the limits (README: Size limits)",
    )


def _cluster(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--address",
        default=None,
        metavar="ADDR",
        help="an existing Dask scheduler, tcp://HOST:PORT (default: a local cluster)",
    )
    parser.add_argument(
        "--workers", type=int, default=None, metavar="N", help="local cluster: worker processes (default: one per core)"
    )


def parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    top = argparse.ArgumentParser(prog="ropeway", description="Rope-over-tower dynamics, cross-checked.")
    sub = top.add_subparsers(dest="command", required=True)
    sub.add_parser("scenarios", help="list the built-in scenarios")
    for name, what in (("galerkin", "the Galerkin sine-mode model"), ("mbs", "the Exudyn multibody model")):
        run = sub.add_parser(name, help=f"run {what}")
        run.add_argument("scenario", nargs="?", default=None, help="built-in name or TOML file (default: reference)")
        run.add_argument("--static", action="store_true", help="static equilibrium only")
        run.add_argument("--verbose", action="store_true", help="print the solver's own console output")
        run.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
        _common(run)
    val = sub.add_parser("validate", help="run both models, compare, write the report")
    val.add_argument("scenario", nargs="?", default=None, help="scenario, 'cableway' or 'all' (default: reference)")
    val.add_argument("--quick", action="store_true", help="coarse settings for a fast smoke check")
    val.add_argument("--pdf", action="store_true", help="also write report.pdf (A4), printed by headless Chromium")
    _common(val)
    cab = sub.add_parser("cableway", help="the cable-way cabin (trolley, bearing, swinging cabin)")
    cab.add_argument(
        "file", nargs="?", default=None, help="TOML file with a [cableway] table (default: the seed's values)"
    )
    cab.add_argument("--model", choices=CABLEWAY_MODELS, default=CABLEWAY_MODELS[0])
    cab.add_argument("--study", default=None, help="a parameter study by name (runs on Dask, as `ropeway study`)")
    _cluster(cab)
    _common(cab)
    study = sub.add_parser("study", help="a parameter study on Dask (grid, sample, optimise, fit)")
    study.add_argument("study", help="built-in study name or study TOML file")
    _cluster(study)
    study.add_argument("--out", type=Path, default=None, metavar="DIR", help="output folder")
    study.add_argument(
        "--save-series", action="store_true", help="keep each run's timeseries.csv and summary.json under DIR/series/"
    )
    bench = sub.add_parser("bench", help="time the reference scenario per model and setting")
    bench.add_argument("--repeat", type=int, default=3, help="timed runs per row (the median is printed)")
    bench.add_argument("--only", choices=("galerkin", "mbs"), default=None, help="one model's rows only")
    bench.add_argument("--scaling", action="store_true", help="Galerkin time and error per mode count, 32..1024")
    bench.add_argument(
        "--study", action="store_true", help="only the studies engine's overhead per run (a local cluster, 2 workers)"
    )
    return top


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``ropeway`` console script."""
    argv = sys.argv[1:] if argv is None else argv
    args = parser().parse_args(argv)
    command_line = "ropeway " + shlex.join(argv)
    with interrupts() as received:
        try:
            return _dispatch(args, command_line)
        except KeyboardInterrupt:
            return _interrupted(received)
        except SystemExit as exc:  # a solver that ends on a signal with its exit status (128 + signal)
            if not (isinstance(exc.code, int) and 128 < exc.code < 160):
                raise
            return _interrupted([exc.code - 128])
        except ScenarioError as exc:
            print(f"ropeway: error: {_one_line(exc)}", file=sys.stderr)
            return 2
        except SolverError as exc:
            if received:  # a solver that reports the interrupt as its own failure
                return _interrupted(received)
            print(f"ropeway: solver failed: {exc}", file=sys.stderr)
            return 1
        except OutputError as exc:
            print(f"ropeway: error: {_one_line(exc)}", file=sys.stderr)
            return 1
        except Exception as exc:
            from validation.validity import InvalidResult

            if not isinstance(exc, InvalidResult):
                raise
            for finding in exc.findings:
                print(f"ropeway: result outside the model's validity: {finding.sentence()}", file=sys.stderr)
            return 1


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).split())


def _interrupted(received: list[int]) -> int:
    number = received[0] if received else int(signal.SIGINT)
    print(f"ropeway: interrupted by {signal.Signals(number).name}", file=sys.stderr)
    return 128 + number


@contextlib.contextmanager
def interrupts() -> Iterator[list[int]]:
    """SIGINT, SIGTERM and SIGHUP raise KeyboardInterrupt (once); yields the signals received.

    A second signal during the clean-up is recorded, not raised, so the
    clean-up finishes. Only the main thread can take signals; elsewhere
    nothing is installed.
    """
    received: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield received
        return

    def handler(number: int, frame: FrameType | None) -> None:
        if _in_finaliser(frame):  # Python drops an exception raised in __del__: deliver the signal again after it
            main = threading.main_thread().ident
            redeliver = threading.Timer(REDELIVER_S, signal.pthread_kill, (main, number))
            redeliver.daemon = True
            redeliver.start()
            return
        received.append(number)
        if len(received) == 1:
            raise KeyboardInterrupt(signal.Signals(number).name)

    previous = {number: signal.signal(number, handler) for number in INTERRUPTS}
    try:
        yield received
    finally:
        for number, old in previous.items():
            signal.signal(number, old)


def _in_finaliser(frame: FrameType | None) -> bool:
    """Whether ``frame`` runs inside a ``__del__`` (where a raised KeyboardInterrupt is printed and ignored)."""
    while frame is not None:
        if frame.f_code.co_name == "__del__":
            return True
        frame = frame.f_back
    return False


def _dispatch(args: argparse.Namespace, command_line: str) -> int:
    if args.command == "scenarios":
        from ropeway_spec.scenario import builtin_names

        print("\n".join(builtin_names()))
        return 0
    if args.command in ("galerkin", "mbs"):
        from ropeway_xcheck.run_cmd import run_model

        return run_model(args, command_line)
    if args.command == "validate":
        from ropeway_xcheck.validate_cmd import run_validate

        return run_validate(args, command_line)
    if args.command == "cableway" and args.study:
        from studies.cableway_study import run_cableway_study

        return run_cableway_study(args, command_line)
    if args.command == "cableway":
        from cableway.command import run_cableway

        return run_cableway(args, command_line)
    if args.command == "study":
        from studies.command import run_study

        return run_study(args, command_line)
    from ropeway_xcheck.bench import run_bench

    return run_bench(args)


if __name__ == "__main__":
    sys.exit(main())
