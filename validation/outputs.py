"""Writing a run's files: static.json, timeseries.csv, summary.json, figures.

Everything is first written into a staging folder beside the output folder;
on success the complete staging folder replaces the output folder as a whole
(one rename that exchanges the two, where the system offers it), so a reused
folder never keeps stale files, a failing or interrupted run leaves nothing
behind, and the old folder is kept until the swap has succeeded.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import io
import json
import os
import shutil
import tempfile
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ropeway_spec.errors import ScenarioError
from ropeway_spec.results import DynamicResult, StaticResult
from ropeway_spec.scenario import Scenario
from validation.provenance import provenance
from validation.signals import liftoff_intervals, liftoff_time, peak

#: static.json keys left out of the summary's static block (the grid and its deflection).
STATIC_GRID = ("x", "w", "wall_time_s")
#: renameat2 flag: swap two paths atomically (Linux 3.15+).
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def check_out(out_dir: str | Path, what: str = "--out") -> None:
    """Raise a one-line ScenarioError unless a run can write ``out_dir``.

    Found before any solving: ``out_dir`` must be a folder if it exists and
    be writable (its cache is carried over), and the nearest existing folder
    above it must be a writable folder (the stage is made beside it).
    """
    out = Path(out_dir).absolute()
    if out.exists() and not out.is_dir():
        raise ScenarioError(f"{what} {out_dir}: exists and is not a directory")
    if out.is_dir() and not os.access(out, os.W_OK | os.X_OK):
        raise ScenarioError(f"{what} {out_dir}: the folder is not writable")
    base = out.parent
    while not base.exists() and base != base.parent:
        base = base.parent
    if not base.is_dir():
        raise ScenarioError(f"{what} {out_dir}: {base} is not a directory")
    if not os.access(base, os.W_OK | os.X_OK):
        raise ScenarioError(f"{what} {out_dir}: {base} is not writable")


@contextlib.contextmanager
def staged_output(out_dir: Path, keep: tuple[str, ...] = ()) -> Iterator[Path]:
    """Yield an empty staging folder; on success it replaces ``out_dir`` as a whole.

    ``keep`` names entries of the old folder carried into the new one (the
    validation's ``cache``). On any exception, also KeyboardInterrupt (the
    command line turns SIGTERM and SIGHUP into one), the stage is removed, the
    old folder is left as it was, and parent folders made here are removed
    again; on bad input (ScenarioError) a folder that did not exist before is
    removed too, so nothing is written.
    """
    out_dir = Path(out_dir).resolve()  # absolute: paths built on the stage stay valid whatever the cwd
    check_out(out_dir)
    existed = out_dir.exists()
    made = _make_parents(out_dir.parent)
    stage = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.staging-", dir=out_dir.parent))
    try:
        yield stage
        _replace(out_dir, stage, keep)
    except BaseException as exc:
        if isinstance(exc, ScenarioError) and not existed:
            shutil.rmtree(out_dir, ignore_errors=True)
        shutil.rmtree(stage, ignore_errors=True)
        _remove_empty(made)
        raise
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _make_parents(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; return the created ones, deepest first."""
    missing = []
    while not folder.exists():
        missing.append(folder)
        folder = folder.parent
    for path in reversed(missing):
        path.mkdir(exist_ok=True)
    return missing


def _remove_empty(folders: list[Path]) -> None:
    for folder in folders:  # deepest first; a folder someone else filled meanwhile stays
        with contextlib.suppress(OSError):
            folder.rmdir()


def _replace(out_dir: Path, stage: Path, keep: tuple[str, ...]) -> None:
    """Carry ``keep`` over, then swap ``stage`` in for ``out_dir`` (the old one ends in ``stage``)."""
    carried = [name for name in keep if (out_dir / name).exists() and not (stage / name).exists()]
    for name in carried:
        os.rename(out_dir / name, stage / name)
    try:
        _swap(stage, out_dir)
    except BaseException:
        for name in carried:  # the old folder is still in place: give its entries back
            with contextlib.suppress(OSError):
                os.rename(stage / name, out_dir / name)
        raise


def _swap(stage: Path, out_dir: Path) -> None:
    """Put ``stage`` at ``out_dir``; an old ``out_dir`` ends at ``stage`` (deleted with it)."""
    if not out_dir.exists():
        try:
            os.rename(stage, out_dir)
            return
        except OSError as exc:  # another run made it meanwhile: swap with that one
            if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST):
                raise
    if _exchange(stage, out_dir):
        return
    old = out_dir.with_name(f".{out_dir.name}.old-{uuid.uuid4().hex[:8]}")
    os.rename(out_dir, old)  # no exchange on this system: two renames, the old folder kept until the second
    try:
        os.rename(stage, out_dir)
    except BaseException:
        os.rename(old, out_dir)
        raise
    shutil.rmtree(old, ignore_errors=True)


def _exchange(a: Path, b: Path) -> bool:
    """Swap two existing paths in one rename (Linux renameat2); False where unsupported."""
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError):
        return False
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.ENOENT, errno.EXDEV, errno.EPERM):
        return False
    raise OSError(code, os.strerror(code), str(b))


def write_json(path: Path, data: Any) -> None:
    """Write JSON (non-finite floats as null)."""
    path.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n")


def write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    """Write equal-length columns as CSV with a header line."""
    names = list(columns)
    table = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    buffer = io.StringIO()
    np.savetxt(buffer, table, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    path.write_text(buffer.getvalue())


def static_block(static: StaticResult) -> dict[str, Any]:
    """The static result without its grid arrays, for summaries."""
    full = static.to_dict()
    return {key: value for key, value in full.items() if key not in STATIC_GRID}


def summary(
    scenario: Scenario,
    static: StaticResult,
    dynamic: DynamicResult | None,
    command: str,
    warnings: list[str] | None = None,
) -> dict[str, Any]:
    """The summary.json content of a run; ``warnings``: validity sentences (validation.validity)."""
    data: dict[str, Any] = {
        "warnings": list(warnings or []),
        "model": static.model,
        "command": command,
        "scenario_name": scenario.name,
        "scenario_hash": scenario.hash(),
        "scenario": scenario.to_dict(),
        "static": static_block(static),
        "wall_time_s": dynamic.wall_time_s if dynamic else static.wall_time_s,
        "solver": dynamic.solver if dynamic else static.solver,
        **provenance(),
    }
    if dynamic is not None:
        columns = dynamic.columns(with_rocker=scenario.beam_count >= 1, with_cabin_force=dynamic.cabin_count > 1)
        if dynamic.cabin_count == 1:
            columns["cabin_force"] = dynamic.cabin_force
        data["peaks"] = {name: peak(dynamic.t, values) for name, values in columns.items() if name != "t"}
        data["liftoff"] = {
            f"sheave{i + 1}": liftoff_intervals(dynamic.t, dynamic.sheave_forces[:, i])
            for i in range(dynamic.sheave_forces.shape[1])
        }
        data["rollers"] = rollers(dynamic, scenario)
        if "cabin_swing_angle" in dynamic.extra:
            data["carriage"] = carriage_peaks(dynamic, scenario.cabin.hanger_length)
    return data


def carriage_peaks(dynamic: DynamicResult, hanger: float) -> dict[str, Any]:
    """The carriage's swing: peak |beta| (rad) and its time (s), peak |acceleration| of the
    cabin's centre of mass per direction (m/s^2) and the swing clearance max l |sin beta| (m)."""
    t, beta = dynamic.t, np.asarray(dynamic.extra["cabin_swing_angle"])
    top = int(np.argmax(np.abs(beta)))
    out: dict[str, Any] = {"peak_abs_swing_angle_rad": float(abs(beta[top])), "t_peak_swing_s": float(t[top])}
    for axis in ("x", "y"):
        acc = np.abs(np.asarray(dynamic.extra[f"cabin_acceleration_{axis}"]))
        out[f"peak_abs_acceleration_{axis}_m_s2"] = float(acc.max())
        out[f"t_peak_acceleration_{axis}_s"] = float(t[int(np.argmax(acc))])
    out["swing_clearance_m"] = float(hanger * np.abs(np.sin(beta)).max())
    return out


def rollers(dynamic: DynamicResult, scenario: Scenario | None = None) -> list[dict[str, Any]]:
    """Per sheave (roller), left to right over all towers: its static force, raw peak and minimum, 20 Hz
    filtered peak (validation.filters), dynamic factor (filtered peak over the static
    force; None when that is zero), lift-off intervals and their total time; N, s.
    With several towers each also names its ``tower`` and its ``tower_roller`` (1-based, left to right)."""
    from validation.filters import lowpass  # scipy.signal: imported when a run is written, not by a refusal

    t, forces = dynamic.t, dynamic.sheave_forces
    filtered = lowpass(t, forces) if forces.shape[1] and len(t) > 1 else forces
    out = []
    towers = scenario.roller_towers() if scenario is not None and len(scenario.towers) > 1 else None
    for i in range(forces.shape[1]):
        static_force, top = float(dynamic.static.sheave_forces[i]), float(np.max(filtered[:, i]))
        where = {"tower": towers[i][0], "tower_roller": towers[i][1]} if towers else {}
        out.append(
            {
                "roller": i + 1,
                **where,
                "static_force_N": static_force,
                "peak_force_N": float(np.max(forces[:, i])),
                "min_force_N": float(np.min(forces[:, i])),
                "peak_filtered_force_N": top,
                "dynamic_factor": top / static_force if static_force > 0 else None,
                "liftoff_intervals": liftoff_intervals(t, forces[:, i]),
                "liftoff_time_s": liftoff_time(t, forces[:, i]),
            }
        )
    return out


def write_run(
    out_dir: Path,
    scenario: Scenario,
    static: StaticResult,
    dynamic: DynamicResult | None,
    command: str,
    figures: bool = True,
    log_text: str | None = None,
    warnings: list[str] | None = None,
) -> None:
    """Write all files of a run into ``out_dir`` atomically (the folder is replaced as a whole)."""
    from validation import plots  # matplotlib only when files are written

    with staged_output(out_dir) as stage:
        write_json(stage / "static.json", _finite(static.to_dict()))
        if dynamic is not None:
            write_csv(
                stage / "timeseries.csv",
                dynamic.columns(
                    with_rocker=scenario.beam_count >= 1,
                    with_cabin_force=[load in ("mass", "oscillator", "carriage") for load in scenario.cabin_loads],
                ),
            )
        write_json(stage / "summary.json", _finite(summary(scenario, static, dynamic, command, warnings)))
        if log_text is not None:
            (stage / "solver.log").write_text(log_text)
        if figures:
            plots.save_run_figures(stage, scenario, static, dynamic)


def _finite(value: Any) -> Any:
    """Replace non-finite floats by None so the JSON stays standard."""
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value
