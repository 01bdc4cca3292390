"""kind = "fit": known parameters recovered from noisy synthetic measurements within the stated intervals."""

from __future__ import annotations

import csv
import json

import numpy as np
from studyhelp import ropeway, study_file

from ropeway_spec.scenario import load_scenario
from validation.api import run

SET = {
    "galerkin.modes": 16,
    "simulation.duration": 1.0,
    "cabin.position": 40.0,
    "cabin.speed": 20.0,
    "output.map_points": 11,
}
TRUE = {"support.contact_stiffness": 1.6e6, "support.body_inertia": 650.0}
SIGNALS = ["sheave1_force", "sheave2_force", "rocker_angle"]


def measurements(path, noise: float = 0.03, seed: int = 7) -> None:
    """The model at TRUE on its own 0.01 s grid plus Gaussian noise of ``noise`` x each signal's std."""
    scenario = load_scenario("reference").with_values(**SET, **TRUE)
    result = run("galerkin", scenario)
    columns = result.columns(with_rocker=True)
    t = np.arange(0.0, 1.0 + 1e-9, 0.01)
    rng = np.random.default_rng(seed)
    data = {"t": t}
    for name in SIGNALS:
        clean = np.interp(t, result.t, columns[name])
        data[name] = clean + rng.normal(0.0, noise * np.std(clean), len(t))
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(data)
        writer.writerows(np.column_stack(list(data.values())).tolist())


STUDY = """
[study]
scenario = "reference"
kind = "fit"
[study.set]
{sets}
[[study.parameter]]
key = "support.contact_stiffness"
low = 3.0e5
high = 5.0e6
initial = 1.0e6
[[study.parameter]]
key = "support.body_inertia"
low = 100.0
high = 2000.0
initial = 400.0
[study.fit]
measured = "measured.csv"
signals = ["sheave1_force", "sheave2_force", "rocker_angle"]
"""


def test_fit_recovers_known_parameters_within_the_intervals(cluster, tmp_path):
    measurements(tmp_path / "measured.csv")
    sets = "\n".join(f'"{k}" = {v}' for k, v in SET.items())
    path = study_file(tmp_path, "fit", STUDY.format(sets=sets))
    out = tmp_path / "out"
    done = ropeway("study", str(path), "--address", cluster.address, "--out", str(out), timeout=900)
    assert done.returncode == 0, done.stderr
    fitted = json.loads((out / "study.json").read_text())["fit"]
    for key, true in TRUE.items():
        f = fitted[key]
        assert abs(f["fitted"] - true) <= f["ci95_half_width"], (key, f)
        assert f["ci95_half_width"] < 0.2 * true, (key, f)  # the data pin it down: the test can fail
        assert abs(f["initial"] - true) > 2 * f["ci95_half_width"]  # it starts outside the interval
    assert "fitted model" not in done.stderr and (out / "figures" / "fit.png").exists()
