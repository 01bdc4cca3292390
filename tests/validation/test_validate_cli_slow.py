"""The central claim: the reference validation passes every check with both real models (slow).

``ropeway validate`` (sections 1-7 of the reference scenario and the cable way's section 8) runs once as a
command (tests/validation/conftest.py); every check with its tolerance is in validation/tolerances.py. A
failure names each failed check with its difference and tolerance.
"""

import json

import pytest
from test_report import TITLES  # the report's section titles, written once

pytestmark = pytest.mark.slow


def _describe(c):
    return f"[{c['section']}] {c['name']}: difference {c['difference']:.4g} > tolerance {c['tolerance']:g} ({c['measure']})"


def test_the_reference_validation_passes_every_check(reference_validation):
    proc, out = reference_validation
    metrics = json.loads((out / "metrics.json").read_text())
    checks = metrics["checks"]
    assert len(checks) > 300  # sections 1-7 of the reference and the cable way: 326 checks when this was written
    assert {c["section"] for c in checks} >= {
        "static",
        "dynamic",
        "liftoff",
        "exact",
        "convergence",
        "solvers",
        "modelling",
        "cableway",
    }
    failed = [_describe(c) for c in checks if not c["passed"]]
    assert not failed, f"{len(failed)} of {len(checks)} checks failed:\n" + "\n".join(failed)
    assert metrics["passed"] is True and metrics["checks_total"] == len(checks)


def test_the_command_states_the_verdict_and_exits_0(reference_validation):
    proc, out = reference_validation
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert f"{json.loads((out / 'metrics.json').read_text())['checks_total']} of" in proc.stdout + proc.stderr
    html = (out / "report.html").read_text()
    assert "PASS" in html
    for title in TITLES:
        assert title in html
    assert (out / "report.md").exists() and any((out / "figures").glob("*.png"))
