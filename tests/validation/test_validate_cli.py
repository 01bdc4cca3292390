"""``ropeway validate`` refuses bad input with exit status 2 and writes nothing."""

import subprocess
import sys

import pytest


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["validate", "--set", "cabin.mass=-1"], "cabin.mass"),
        (["validate", "no-such-scenario"], "no-such-scenario"),
        (["validate", "cableway", "--set", "cabin.mass=800"], "--set"),
    ],
)
def test_bad_input_exits_2_and_writes_nothing(tmp_path, argv, needle):
    out = tmp_path / "v"
    proc = subprocess.run(
        [sys.executable, "-m", "ropeway_xcheck.cli", *argv, "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    assert needle in proc.stderr and "\n" not in proc.stderr.strip()  # one line naming the problem
    assert not out.exists()
