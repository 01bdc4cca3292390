"""Study files, designs, keys, metrics: no cluster needed."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import pytest
from studyhelp import SMALL, study_file

from ropeway_spec.results import DynamicResult, StaticResult
from ropeway_spec.scenario import load_scenario
from studies import design, fit
from studies.spec import builtin_names, load_study
from validation.metrics import run_metrics
from validation.signals import liftoff_time, local_maxima

ROOT = Path(__file__).resolve().parents[2]


def test_grid_is_the_product_first_parameter_slowest(tmp_path):
    study = load_study(str(study_file(tmp_path, "s", SMALL)))
    assert design.points(study) == [
        {"cabin.speed": 10.0, "support.axle_height": 0.3},
        {"cabin.speed": 10.0, "support.axle_height": 40.0},
        {"cabin.speed": 25.0, "support.axle_height": 0.3},
        {"cabin.speed": 25.0, "support.axle_height": 40.0},
    ]


@pytest.mark.parametrize("method", ["sobol", "lhs"])
def test_sample_is_seeded_and_inside_the_bounds(tmp_path, method):
    body = (
        SMALL.replace('kind = "grid"', f'kind = "sample"\ncount = 8\nmethod = "{method}"\nseed = 3')
        .replace("values = [10.0, 25.0]", "low = 10.0\nhigh = 25.0")
        .replace("values = [0.3, 40.0]", "low = 0.2\nhigh = 0.4")
    )
    study = load_study(str(study_file(tmp_path, "s", body)))
    a, b = design.points(study), design.points(study)
    assert a == b and len(a) == 8 and len({p["cabin.speed"] for p in a}) == 8
    assert all(10 <= p["cabin.speed"] <= 25 and 0.2 <= p["support.axle_height"] <= 0.4 for p in a)


def test_run_key_follows_the_resolved_scenario_and_model(tmp_path):
    study = load_study(str(study_file(tmp_path, "s", SMALL)))
    runs = design.runs(study)
    assert len({r.key for r in runs}) == 4
    again = design.runs(study)
    assert [r.key for r in runs] == [r.key for r in again]
    other = design.run_key("mbs", runs[0].scenario)
    assert other != runs[0].key


def test_ringing_sets_the_duration_from_the_speed(tmp_path):
    body = SMALL.replace('kind = "grid"', 'kind = "grid"\nringing = 2.0').replace(
        "values = [0.3, 40.0]", "values = [0.3]"
    )
    study = load_study(str(study_file(tmp_path, "s", body)))
    durations = [r.scenario.simulation.duration for r in design.runs(study)]
    assert durations == pytest.approx([100 / 10 + 2, 100 / 25 + 2])


def test_builtin_studies_resolve():
    assert {"speed-response", "mass-stiffness", "rocker-design", "fit"} <= set(builtin_names())
    speed = load_study("speed-response")
    runs = design.runs(speed)
    speeds = sorted({dict(r.point)["cabin.speed"] for r in runs})
    assert len(speeds) >= 200 and speeds[0] == 2.0 and speeds[-1] == 40.0
    assert {r.model for r in runs} == {"galerkin", "mbs"} and sum(r.model == "mbs" for r in runs) >= 5
    grid = design.runs(load_study("mass-stiffness"))
    assert len(grid) == 36
    assert load_study("rocker-design").kind == "optimise"
    measured = fit.prepare(load_study("fit"))  # its shipped measurement is found and read
    assert set(measured["signals"]) == {"sheave1_force", "sheave2_force", "rocker_angle"}


def test_local_maxima_and_liftoff_time():
    assert local_maxima(np.array([0, 1, 0, 2, 2, 1, 3])).tolist() == [1, 2]
    t = np.arange(6) * 0.5
    assert liftoff_time(t, np.array([5.0, 0.0, 0.0, 5.0, 0.5, 5.0])) == pytest.approx(1.5)


def test_run_metrics_on_a_made_up_run():
    scenario = load_scenario("reference")
    t = np.arange(0, 1.0001, 0.002)
    n = len(t)
    forces = np.column_stack([4000 + 1000 * np.sin(np.pi * t), np.where(t > 0.5, 0.0, 4000.0)])
    static = StaticResult(
        "galerkin", np.zeros(2), np.zeros(2), 0.0, np.array([4000.0, 4000.0]), np.zeros((2, 2)), 0.0, 3924.0, 0.0
    )
    cabin_x = np.minimum(200 * t, 100.0)
    angle = 0.01 * np.sin(20 * t)
    r = DynamicResult(
        "galerkin",
        static,
        t,
        cabin_x,
        np.zeros(n),
        -0.1 * t,
        angle,
        forces,
        np.full(n, 400 * 9.81 + 400 * 2.0),
        np.zeros(0),
        np.zeros((n, 0)),
        np.zeros(2),
        np.zeros((n, 2)),
        0.0,
    )
    m = run_metrics(r, scenario)
    assert m["peak_sheave1_force"] == pytest.approx(5000, rel=1e-6)
    assert m["dynamic_factor_sheave1"] == pytest.approx(5000 / 4000, rel=1e-3)  # smooth: filtering keeps it
    assert m["liftoff_time_sheave2"] == pytest.approx(0.5, abs=0.003)
    assert m["peak_rocker_angle"] == pytest.approx(0.01, rel=1e-3)
    assert m["peak_cabin_acceleration"] == pytest.approx(2.0)
    assert m["peak_w_under_cabin"] == pytest.approx(0.05, abs=0.002)  # while on the rope (t < 0.5 s)
    maxima = [float(v) for v in m["rocker_ringing_maxima"].split(";")]
    assert maxima and all(v == pytest.approx(0.01, rel=1e-3) for v in maxima)
    assert math.isnan(run_metrics(r, scenario.with_values(**{"cabin.load": "force"}))["peak_cabin_acceleration"])


def _imports(folder: str) -> set[str]:
    found = set()
    for file in (ROOT / folder).rglob("*.py"):
        for node in ast.walk(ast.parse(file.read_text())):
            if isinstance(node, ast.Import):
                found |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module:
                found.add(node.module)
    return found


def test_studies_sit_beside_the_application():
    assert not [m for m in _imports("studies") if m.split(".")[0] == "ropeway_xcheck"]
    for below in ("ropeway_spec", "galerkin", "mbs_ropeway", "validation", "cableway"):
        assert not [m for m in _imports(below) if m.split(".")[0] == "studies"], below
