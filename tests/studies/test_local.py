"""A study on its own local cluster: Ctrl-C stops it cleanly and keeps what finished."""

from __future__ import annotations

import os
import signal
import time

import psutil
from studyhelp import SMALL, ropeway, study_file
from test_cluster import _start, _wait_rows, table

#: Five runs of about half a second each (the numpy steps over 4 s), so that Ctrl-C after the first row
#: lands among them: 0.4 s on the compiled steps took 10 ms a run, all five done before the signal.
FIVE = (
    SMALL.replace("values = [10.0, 25.0]", "values = [8.0, 12.0, 16.0, 20.0, 24.0]")
    .replace("values = [0.3, 40.0]", "values = [0.3]")
    .replace('"simulation.duration" = 0.4', '"simulation.duration" = 4.0\n"galerkin.kernel" = "numpy"')
)


def test_ctrl_c_stops_the_local_cluster_and_keeps_the_rows(tmp_path):
    path, out = study_file(tmp_path, "five", FIVE), tmp_path / "out"
    proc = _start(path, out, "--workers", "1")
    _wait_rows(out, 1, proc)
    children = psutil.Process(proc.pid).children(recursive=True)
    assert children, "the local cluster runs in child processes"
    os.kill(proc.pid, signal.SIGINT)  # Ctrl-C reaches the command only (its workers ignore SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "run the same command to resume" in stderr
    time.sleep(1)
    assert not [c for c in children if c.is_running() and c.status() != psutil.STATUS_ZOMBIE]
    kept = len(list((out / "rows").glob("*.json")))
    assert 1 <= kept < 5 and len(table(out)) == kept  # the partial runs.csv has the finished rows
    done = ropeway("study", str(path), "--workers", "1", "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert f"{5 - kept} runs computed, {kept} reused" in done.stdout
    assert [r["cabin.speed"] for r in table(out)] == ["8.0", "12.0", "16.0", "20.0", "24.0"]
