"""`ropeway galerkin` end to end: the files it writes and the bad inputs it refuses."""

import csv
import json

import numpy as np
import pytest

from ropeway_xcheck.cli import main

SHORT = ["--set", "simulation.duration=0.3", "--set", "galerkin.modes=16"]


def test_dynamic_run_writes_static_timeseries_summary_and_figures(tmp_path):
    out = tmp_path / "run"
    assert main(["galerkin", "level1", *SHORT, "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "deflection_map.png",
        "solver.log",
        "static.json",
        "static.png",
        "summary.json",
        "timeseries.csv",
        "timeseries.png",
    ]
    static = json.loads((out / "static.json").read_text())
    for key in ("x", "w", "max_sag", "rocker_angle", "sheave_forces", "sheave_points", "cabin_x"):
        assert key in static
    assert static["max_sag"] == pytest.approx(-min(static["w"])) and static["rocker_angle"] == 0.0
    assert 25.0 in static["x"] and 50.0 in static["x"] and static["cabin_x"] == 25.0
    with open(out / "timeseries.csv") as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == [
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
    ]  # level 1: an oscillator cabin
    table = np.array(rows[1:], dtype=float)
    assert len(table) == 151 and np.allclose(table[:, 0], np.arange(151) * 0.002)
    summary = json.loads((out / "summary.json").read_text())
    for key in ("static", "peaks", "liftoff", "wall_time_s", "solver", "scenario", "scenario_hash"):
        assert key in summary
    assert summary["solver"]["solver"] == "modal" and summary["solver"]["steps"] > 0
    assert summary["peaks"]["sheave1_force"]["max"] == pytest.approx(table[:, 5].max(), rel=1e-8)
    assert summary["scenario"]["galerkin"]["modes"] == 16


def test_rocker_run_has_the_rocker_angle_column(tmp_path):
    out = tmp_path / "rocker"
    assert main(["galerkin", *SHORT, "--no-figures", "--set", "output.probes=[37.5]", "--out", str(out)]) == 0
    header = (out / "timeseries.csv").read_text().splitlines()[0]
    assert header == (
        "t,cabin_x,cabin_y,rope_w_at_cabin,cabin_force,rocker_angle,sheave1_force,sheave2_force,w_at_37.5"
    )  # the reference cabin is an oscillator: its force is a column


@pytest.mark.parametrize("load", ["mass", "oscillator"])
def test_varying_cabin_force_is_a_column_equal_to_the_summary_peaks(tmp_path, load):
    out = tmp_path / load
    assert (
        main(["galerkin", "bare-string", *SHORT, "--no-figures", "--set", f"cabin.load={load}", "--out", str(out)]) == 0
    )
    with open(out / "timeseries.csv") as handle:
        rows = list(csv.reader(handle))
    assert rows[0][:5] == ["t", "cabin_x", "cabin_y", "rope_w_at_cabin", "cabin_force"]
    force = np.array(rows[1:], dtype=float)[:, 4]
    peaks = json.loads((out / "summary.json").read_text())["peaks"]["cabin_force"]
    assert peaks["max"] == pytest.approx(force.max(), rel=1e-8)
    # the force varies about the weight (400 kg): not a constant, not zero
    assert 0.5 * 400 * 9.81 < np.median(force[1:]) < 1.5 * 400 * 9.81 and np.ptp(force[1:]) > 1.0


@pytest.mark.parametrize("solver", ["modal", "RK45"])
def test_a_scenario_with_no_point_forces_runs(tmp_path, solver):
    """No sheave, no cabin: nothing couples the modes (was: a reshape of size 0, a TypeError)."""
    empty = tmp_path / "empty.toml"
    empty.write_text("")
    out = tmp_path / solver
    assert (
        main(
            [
                "galerkin",
                str(empty),
                "--no-figures",
                "--set",
                "simulation.duration=0.05",
                "--set",
                "output.probes=[25.0, 50.0, 75.0]",
                "--set",
                f"galerkin.solver={solver}",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    with open(out / "timeseries.csv") as handle:
        rows = list(csv.reader(handle))
    probes = np.array([row[-3:] for row in rows[1:]], dtype=float)  # w_at_<x>: no cabin, so cabin_x is nan
    assert rows[0][-3:] == ["w_at_25", "w_at_50", "w_at_75"] and len(probes) == 26
    # it starts in its own static equilibrium and nothing loads it: the sag stays (below 1e-9 m of motion)
    assert np.all(np.isfinite(probes)) and np.ptp(probes, axis=0).max() < 1e-9 and probes[0, 1] < -0.3


def test_static_only_writes_no_timeseries(tmp_path, capsys):
    out = tmp_path / "static"
    assert main(["galerkin", "level3", "--static", "--no-figures", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["solver.log", "static.json", "summary.json"]
    assert json.loads((out / "static.json").read_text())["rocker_angle"] > 0
    assert "max static sag" in capsys.readouterr().out


MALFORMED = "[rope]\nspan = = 100\n"


@pytest.mark.parametrize(
    "argv, words",
    [
        (["MALFORMED"], "malformed TOML"),
        (["level1", "--set", "rope.colour=1"], "rope.colour: unknown key"),
        (["level1", "--set", "cabin.mass=-400"], "cabin.mass: must be > 0"),
        (["level1", "--set", "support.sheave_x=[50.0, 150.0]"], "support.sheave_x[1]: 150.0 m is outside the span"),
        (["bare-string", "--set", "cabin.speed=200"], "cabin.speed: 200.0 m/s is at or above the rope's wave speed"),
        (
            ["reference", "--set", "support.body_mass=1e6", "--set", "support.axle_height=2.0"],
            "support: the rocker has no static equilibrium",
        ),
        (["reference", "--set", "support.pivot=[55.0, -5.0]"], "support: the rope is off both rocker sheaves"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, argv, words):
    if argv[0] == "MALFORMED":
        bad = tmp_path / "bad.toml"
        bad.write_text(MALFORMED)
        argv = [str(bad)]
    out = tmp_path / "out"
    assert main(["galerkin", *argv, "--no-figures", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name != "bad.toml"]
