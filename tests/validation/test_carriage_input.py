"""Bad input of the carriage: one line naming the key, exit 2, nothing written (both model commands)."""

from __future__ import annotations

import pytest

from ropeway_xcheck.cli import main

CASES = [
    ("cabin.trolley_mass=0", "cabin.trolley_mass"),
    ("cabin.bearing_mass=-1", "cabin.bearing_mass"),
    ("cabin.mass=0", "cabin.mass"),
    ("cabin.cabin_inertia=0", "cabin.cabin_inertia"),
    ("cabin.hanger_length=0", "cabin.hanger_length"),
    ("cabin.position=100", "cabin.position"),  # at the right anchor: no rope ahead
    ("simulation.duration=100", "simulation.duration"),  # the drive would run off the span
    ("cabin.hanger=2", "cabin.hanger"),  # unknown key
]


@pytest.mark.parametrize("command", ["galerkin", "mbs"])
@pytest.mark.parametrize("setting, key", CASES)
def test_bad_carriage_input_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, command, setting, key):
    out = tmp_path / "out"
    assert main([command, "carriage", "--set", setting, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{key}:" in err, err
    assert not out.exists()
