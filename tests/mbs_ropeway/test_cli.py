"""``ropeway mbs`` end to end: files, columns, the solver log, clean errors."""

from __future__ import annotations

import csv
import json

import pytest

from ropeway_xcheck.cli import main

SHORT = ["--set", "simulation.duration=0.1"]


def _run(tmp_path, *args):
    out = tmp_path / "out"
    return main(["mbs", *args, "--out", str(out)]), out


def _header(path):
    with open(path) as handle:
        return next(csv.reader(handle))


def test_dynamic_run_writes_the_galerkin_files(tmp_path, capfd):
    code, out = _run(tmp_path, "level1", "--no-figures", *SHORT)
    assert code == 0
    assert sorted(p.name for p in out.iterdir()) == ["solver.log", "static.json", "summary.json", "timeseries.csv"]
    assert _header(out / "timeseries.csv") == [
        "t",
        "cabin_x",
        "cabin_y",
        "rope_w_at_cabin",
        "cabin_force",
        "sheave1_force",
        "sheave2_force",
        "w_at_25",
        "w_at_55",
        "w_at_75",
    ]
    rows = (out / "timeseries.csv").read_text().splitlines()
    assert len(rows) == 1 + 51  # t = 0, 0.002, ..., 0.1
    static = json.loads((out / "static.json").read_text())
    for key in ("x", "w", "max_sag", "rocker_angle", "sheave_forces", "sheave_points", "cabin_x", "cabin_force"):
        assert key in static
    assert static["model"] == "mbs" and static["cabin_x"] == 25.0 and 25.0 in static["x"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == "mbs" and summary["wall_time_s"] > 0
    assert summary["solver"]["segments"][0]["steps"] == 100
    assert "horizontal_tension_left_N" in summary["static"]["extra"]
    log = (out / "solver.log").read_text()
    assert "EXUDYN" in log and "implicit second order" in log and "static solver" in log
    assert "EXUDYN" not in capfd.readouterr().out  # Exudyn's console output went to the log


def test_verbose_prints_exudyn_and_writes_no_log(tmp_path, capfd):
    code, out = _run(tmp_path, "level1", "--no-figures", "--verbose", *SHORT)
    assert code == 0
    assert not (out / "solver.log").exists()
    assert "EXUDYN" in capfd.readouterr().out


def test_rocker_run_has_the_angle_column_and_static_only_has_figures(tmp_path):
    code, out = _run(tmp_path, "reference", "--no-figures", *SHORT)
    assert code == 0
    assert _header(out / "timeseries.csv")[:6] == [
        "t",
        "cabin_x",
        "cabin_y",
        "rope_w_at_cabin",
        "cabin_force",
        "rocker_angle",
    ]  # an oscillator cabin: its force is a column
    code, out2 = main(["mbs", "--static", "--out", str(tmp_path / "static")]), tmp_path / "static"
    assert code == 0
    names = {p.name for p in out2.iterdir()}
    assert {"static.json", "summary.json", "solver.log"} <= names and "timeseries.csv" not in names
    assert any(name.endswith(".png") for name in names)


@pytest.mark.parametrize(
    "args, words",
    [
        (["--set", "rope.colour=1"], "rope.colour"),
        (["--set", "cabin.mass=-1"], "cabin.mass"),
        (["level1", "--set", "support.sheave_x=[50.0, 150.0]"], "support.sheave_x"),
        (["--set", "cabin.speed=200"], "cabin.speed"),
        (["--set", "mbs.step=0.003"], "mbs.step"),
        (["--set", "support.body_mass=1e6", "--set", "support.axle_height=2.0"], "no stable equilibrium"),
    ],
)
def test_bad_input_is_exit_2_with_nothing_written(tmp_path, capfd, args, words):
    code, out = _run(tmp_path, *args, "--no-figures", *SHORT)
    err = capfd.readouterr().err
    assert code == 2
    assert words in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_malformed_toml_is_exit_2(tmp_path, capfd):
    bad = tmp_path / "bad.toml"
    bad.write_text("[rope\nspan = 1")
    code, out = _run(tmp_path, str(bad))
    assert code == 2 and "malformed TOML" in capfd.readouterr().err
    assert not out.exists()


def test_solver_failure_is_exit_1_with_exudyns_message(tmp_path, capfd):
    # A Newton tolerance below round-off cannot be met: Exudyn stops the run.
    code, out = _run(tmp_path, "level1", "--no-figures", "--set", "mbs.newton_rtol=1e-15", *SHORT)
    err = capfd.readouterr().err
    assert code == 1
    assert "Exudyn generalized_alpha integrator failed" in err and "Newton" in err
    assert not out.exists()
