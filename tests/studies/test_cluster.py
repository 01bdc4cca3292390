"""Studies on a real cluster: a scheduler and a worker started as separate processes on loopback."""

from __future__ import annotations

import csv
import io
import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from studyhelp import BIN, SMALL, Cluster, ropeway, study_file

METRICS = [
    "peak_sheave1_force",
    "min_sheave1_force",
    "peak_sheave1_force_filtered",
    "dynamic_factor_sheave1",
    "liftoff_time_sheave1",
    "peak_sheave2_force",
    "min_sheave2_force",
    "peak_sheave2_force_filtered",
    "dynamic_factor_sheave2",
    "liftoff_time_sheave2",
    "peak_rocker_angle",
    "peak_w_under_cabin",
    "peak_cabin_acceleration",
]

#: Six points of 1.4-2.2 s each (RK45 on 64 modes for 6 s; one worker thread), so that a kill after the first
#: rows lands midway. At SMALL's 16 modes and 0.4 s a run takes 11 ms: the rest of the study could finish
#: before the kill, and the test then failed with exit 0.
SIX = (
    SMALL.replace("values = [10.0, 25.0]", "values = [8.0, 12.0, 16.0, 20.0, 24.0, 28.0]")
    .replace("values = [0.3, 40.0]", "values = [0.3]")
    .replace('"galerkin.modes" = 16', '"galerkin.modes" = 64\n"galerkin.solver" = "RK45"')
    .replace('"simulation.duration" = 0.4', '"simulation.duration" = 6.0')
)


def table(out: Path) -> list[dict[str, str]]:
    """runs.csv as dicts, without the wall time (it differs from run to run)."""
    rows = list(csv.DictReader(io.StringIO((out / "runs.csv").read_text())))
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


def test_small_study_through_address(cluster, tmp_path):
    out = tmp_path / "out"
    done = ropeway(
        "study",
        str(study_file(tmp_path, "small", SMALL)),
        "--address",
        cluster.address,
        "--out",
        str(out),
        "--save-series",
    )
    assert done.returncode == 0, done.stderr
    header = (out / "runs.csv").read_text().splitlines()[0].split(",")
    assert header[:5] == ["cabin.speed", "support.axle_height", "model", "status", "message"]
    assert header[5 : 5 + len(METRICS)] == METRICS and header[-1] == "wall_time_s"
    rows = table(out)
    assert [(r["cabin.speed"], r["support.axle_height"]) for r in rows] == [
        ("10.0", "0.3"),
        ("10.0", "40.0"),
        ("25.0", "0.3"),
        ("25.0", "40.0"),
    ]
    assert [r["status"] for r in rows] == ["ok", "failed", "ok", "failed"]
    assert "no static equilibrium" in rows[1]["message"]  # the solver's own words
    assert float(rows[2]["dynamic_factor_sheave1"]) > 1.0
    info = json.loads((out / "study.json").read_text())
    assert info["cluster"]["address"] == cluster.address and info["cluster"]["runs_computed"] == 4
    assert "<img" in (out / "study.html").read_text()
    series = sorted(p.name for p in (out / "series").iterdir())
    assert series == ["00000-galerkin", "00002-galerkin"]  # failed runs leave nothing behind
    assert (out / "series" / "00000-galerkin" / "timeseries.csv").exists()
    again = ropeway("study", str(study_file(tmp_path, "small", SMALL)), "--address", cluster.address, "--out", str(out))
    assert again.returncode == 0 and "0 runs computed, 4 reused" in again.stdout
    assert table(out) == rows


def _start(path: Path, out: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [str(BIN / "ropeway"), "study", str(path), "--out", str(out), *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def _wait_rows(out: Path, count: int, proc: subprocess.Popen, timeout: float = 240) -> int:
    end = time.monotonic() + timeout
    while time.monotonic() < end and proc.poll() is None:
        found = len(list((out / "rows").glob("*.json"))) if (out / "rows").exists() else 0
        if found >= count:
            return found
        time.sleep(0.1)
    raise AssertionError(f"study ended or stalled before {count} rows: {proc.poll()}")


@pytest.mark.slow  # 40-80 s of cluster start-ups and studies: with the slow tests
def test_killed_study_resumes_with_only_the_missing_runs(cluster, tmp_path):
    path = study_file(tmp_path, "six", SIX)
    reference = tmp_path / "reference"
    assert ropeway("study", str(path), "--address", cluster.address, "--out", str(reference)).returncode == 0
    out = tmp_path / "out"
    proc = _start(path, out, "--address", cluster.address)
    _wait_rows(out, 2, proc)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(10)
    kept = len(list((out / "rows").glob("*.json")))
    assert 2 <= kept < 6
    done = ropeway("study", str(path), "--address", cluster.address, "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert f"{6 - kept} runs computed, {kept} reused" in done.stdout
    assert table(out) == table(reference)


@pytest.mark.slow  # 60-120 s (two clusters, one killed): with the slow tests
def test_dying_cluster_gives_exit_1_and_resumes_later(tmp_path):
    path = study_file(tmp_path, "six", SIX)
    out = tmp_path / "out"
    first = Cluster(tmp_path)
    try:
        proc = _start(path, out, "--address", first.address)
        _wait_rows(out, 1, proc)
        first.kill_scheduler()
        _, stderr = proc.communicate(timeout=60)
        assert proc.returncode == 1, stderr
        assert "cluster failed" in stderr.strip().splitlines()[-1]
    finally:
        first.stop()
    kept = len(list((out / "rows").glob("*.json")))
    assert 1 <= kept < 6
    second = Cluster(tmp_path)
    try:
        done = ropeway("study", str(path), "--address", second.address, "--out", str(out))
    finally:
        second.stop()
    assert done.returncode == 0, done.stderr
    assert f"{6 - kept} runs computed, {kept} reused" in done.stdout
    assert [r["status"] for r in table(out)] == ["ok"] * 6
