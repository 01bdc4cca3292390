"""``ropeway validate --quick`` end to end with both real models (slow: ~1 min on 2 cores)."""

import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow


def test_quick_validation_writes_the_report_and_an_honest_exit_status(tmp_path):
    out = tmp_path / "v"
    proc = subprocess.run([sys.executable, "-m", "ropeway_xcheck.cli", "validate", "--quick", "--out", str(out)],
                          capture_output=True, text=True, timeout=900)
    metrics = json.loads((out / "metrics.json").read_text())
    assert proc.returncode == (0 if metrics["passed"] else 1), proc.stderr
    assert metrics["checks_total"] > 100
    html = (out / "report.html").read_text()
    for title in ("1 Static equilibrium", "2 Dynamic run", "3 Lift-off", "4 Exact solutions", "5 Convergence",
                  "6 Solvers", "7 Modelling differences"):
        assert title in html
    assert (out / "report.md").exists() and any((out / "figures").glob("*.png"))

