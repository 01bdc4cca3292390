"""Helpers of the study tests: a real Dask cluster (`dask scheduler` and `dask worker` as separate
processes on loopback), the ropeway command as a process, small study files."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

BIN = Path(sys.executable).parent
ROOT = Path(__file__).resolve().parents[2]


def free_port() -> int:
    """A TCP port nobody listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """A scheduler and one single-threaded worker, each its own process group."""

    def __init__(self, workdir: Path):
        self.port = free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        log = open(workdir / "cluster.log", "ab")
        self.scheduler = subprocess.Popen(
            [str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", str(self.port), "--no-dashboard"],
            stdout=log,
            stderr=log,
            start_new_session=True,
        )
        _wait_port(self.port)
        self.worker = subprocess.Popen(
            [
                str(BIN / "dask"),
                "worker",
                self.address,
                "--nthreads",
                "1",
                "--nworkers",
                "1",
                "--no-dashboard",
                "--memory-limit",
                "1.5GiB",
            ],
            stdout=log,
            stderr=log,
            start_new_session=True,
            cwd=workdir,
        )
        _wait_worker(self.address)

    def kill_scheduler(self) -> None:
        """The scheduler dies at once (the cluster is gone)."""
        os.killpg(self.scheduler.pid, signal.SIGKILL)
        self.scheduler.wait(10)

    def stop(self) -> None:
        """End both processes (only these, by their group ids)."""
        for proc in (self.worker, self.scheduler):
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in (self.worker, self.scheduler):
            try:
                proc.wait(15)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(5)


def _wait_port(port: int, timeout: float = 60.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    raise RuntimeError(f"no scheduler on port {port}")


def _wait_worker(address: str, timeout: float = 90.0) -> None:
    from distributed import Client

    with Client(address, timeout="20s", set_as_default=False) as client:
        client.wait_for_workers(1, timeout=timeout)


def ropeway(*args: str, timeout: float = 300, **kwargs) -> subprocess.CompletedProcess:
    """Run the ropeway command as a separate process."""
    return subprocess.run([str(BIN / "ropeway"), *args], capture_output=True, text=True, timeout=timeout, **kwargs)


def study_file(folder: Path, name: str, body: str) -> Path:
    """Write a study TOML and return its path."""
    path = folder / f"{name}.toml"
    path.write_text(body)
    return path


#: A cheap study: 16 modes, 0.4 s, one point that the rocker cannot hold (a failed row).
SMALL = """
[study]
scenario = "reference"
models = ["galerkin"]
kind = "grid"
[study.set]
"galerkin.modes" = 16
"simulation.duration" = 0.4
"output.map_points" = 11
[[study.parameter]]
key = "cabin.speed"
values = [10.0, 25.0]
[[study.parameter]]
key = "support.axle_height"
values = [0.3, 40.0]
"""
