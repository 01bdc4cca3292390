"""Bad input: one line naming the key and the problem, exit 2, within 10 s, nothing written."""

from __future__ import annotations

import time

import pytest
from studyhelp import SMALL, free_port, ropeway, study_file

CASES = {
    "unknown-key": (SMALL.replace('kind = "grid"', 'kind = "grid"\ncolour = "red"'), "study.colour: unknown key"),
    "parameter-key": (SMALL.replace('key = "cabin.speed"', 'key = "cabin.sped"'), "'cabin.sped' is not a key"),
    "empty-values": (SMALL.replace("values = [10.0, 25.0]", "values = []"), "empty range"),
    "empty-start-stop": (SMALL.replace("values = [10.0, 25.0]", "start = 5.0\nstop = 5.0\ncount = 3"), "empty range"),
    "empty-sample": (
        SMALL.replace('kind = "grid"', 'kind = "sample"\ncount = 4')
        .replace("values = [10.0, 25.0]", "low = 20.0\nhigh = 10.0")
        .replace("values = [0.3, 40.0]", "low = 0.2\nhigh = 0.4"),
        "empty range",
    ),
    "bad-value": (SMALL.replace("values = [10.0, 25.0]", "values = [10.0, 500.0]"), "cabin.speed"),
    "unknown-kind": (SMALL.replace('kind = "grid"', 'kind = "grif"'), "study.kind"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_study_is_one_line_exit_2_and_writes_nothing(tmp_path, case):
    body, expected = CASES[case]
    out = tmp_path / "out"
    start = time.monotonic()
    done = ropeway("study", str(study_file(tmp_path, case, body)), "--out", str(out), timeout=30)
    assert time.monotonic() - start < 10
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0], done.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    "address", ["localhost:8786", "tcp://127.0.0.1", "tcp://127.0.0.1:{port}", "tcp://10.255.255.1:8786"]
)
def test_bad_or_unreachable_address_is_exit_2_within_10_s(tmp_path, address):
    out = tmp_path / "out"
    start = time.monotonic()
    done = ropeway(
        "study",
        str(study_file(tmp_path, "s", SMALL)),
        "--out",
        str(out),
        "--address",
        address.format(port=free_port()),
        timeout=30,
    )
    assert time.monotonic() - start < 10, done.stderr
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "--address" in lines[0], done.stderr
    assert not out.exists()


def test_unknown_study_name(tmp_path):
    done = ropeway("study", "no-such-study", "--out", str(tmp_path / "out"), timeout=30)
    assert done.returncode == 2 and "neither a built-in" in done.stderr
