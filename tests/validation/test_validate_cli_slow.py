"""The central claim: the reference validation passes every check with both real models (slow).

``validation.api.validate`` runs what ``ropeway validate`` runs (sections 1-7 of the reference scenario);
every check with its tolerance is in validation/tolerances.py. A failure names each failed check with its
difference and tolerance.
"""

import json
import shutil
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow


def _describe(c):
    return f"[{c.section}] {c.name}: difference {c.difference:.4g} > tolerance {c.tolerance:g} ({c.measure})"


def test_the_reference_validation_passes_every_check(reference_report):
    report = reference_report
    assert len(report.checks) > 300  # sections 1-7 of the reference: 314 checks when this was written
    assert {c.section for c in report.checks} >= {
        "static",
        "dynamic",
        "liftoff",
        "exact",
        "convergence",
        "solvers",
        "modelling",
    }
    failed = [_describe(c) for c in report.failed]
    assert not failed, f"{len(failed)} of {len(report.checks)} checks failed:\n" + "\n".join(failed)
    assert report.passed


def test_the_command_states_the_verdict_and_exits_0(reference_report, run_cache_dir, tmp_path):
    # The command line over the same runs (the cache copied in: the report, not the models, is under test).
    out = tmp_path / "v"
    shutil.copytree(run_cache_dir, out / "cache")
    proc = subprocess.run(
        [sys.executable, "-m", "ropeway_xcheck.cli", "validate", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=1800,
    )
    metrics = json.loads((out / "metrics.json").read_text())
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert metrics["passed"] is True and metrics["checks_total"] == len(reference_report.checks)
    assert not [c for c in metrics["checks"] if not c["passed"]]
    html = (out / "report.html").read_text()
    assert "PASS" in html
    for title in (
        "1 Static equilibrium",
        "2 Dynamic run",
        "3 Lift-off",
        "4 Exact solutions",
        "5 Convergence",
        "6 Solvers",
        "7 Modelling differences",
    ):
        assert title in html
    assert (out / "report.md").exists() and any((out / "figures").glob("*.png"))
