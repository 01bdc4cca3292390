"""``ropeway cableway --study NAME`` runs through the studies engine: the numbers of a run in this process,
its rows stored, the same command again reusing them without a cluster."""

from __future__ import annotations

import json

from cableway.command import run_study
from cableway.params import load_cableway, study
from ropeway_xcheck.cli import main
from studies.cableway_study import case_runs
from validation.outputs import write_csv

SET = ["--set", "cableway.duration=0.5"]


def test_cableway_study_runs_on_the_engine_and_reuses_its_rows(tmp_path, capsys):
    out = tmp_path / "cf"
    argv = ["cableway", "--study", "cf", *SET, "--workers", "1", "--out", str(out)]
    assert main(argv) == 0
    assert "dask: scheduler" in capsys.readouterr().err  # the engine's cluster ran the cases
    assert sorted(p.name for p in out.iterdir()) == [
        "cf.png",
        "cf=10000.csv",
        "cf=30000.csv",
        "cf=50000.csv",
        "rows",
        "summary.json",
    ]
    assert json.loads((out / "summary.json").read_text())["cases"][1]["parameters"]["cf"] == 3e4
    plan = study("cf", load_cableway(None, ["cableway.duration=0.5"]))
    assert sorted(p.stem for p in (out / "rows").glob("*.json")) == sorted(r.key for r in case_runs(plan, "ode"))
    here = tmp_path / "here"
    here.mkdir()
    for case, result in zip(plan.cases, run_study(plan, "ode")):
        write_csv(here / f"{case.stem}.csv", result.columns())
        assert (out / f"{case.stem}.csv").read_text() == (here / f"{case.stem}.csv").read_text()
    files = {p.name: p.read_bytes() for p in out.iterdir() if p.suffix == ".csv"}
    summary = json.loads((out / "summary.json").read_text())
    assert main(argv) == 0
    assert "dask: scheduler" not in capsys.readouterr().err  # every row stored: no cluster started
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.suffix == ".csv"} == files
    assert json.loads((out / "summary.json").read_text())["cases"] == summary["cases"]


def test_cableway_study_refuses_a_bad_cluster_setting_before_anything_runs(tmp_path, capsys):
    for extra in (["--workers", "0"], ["--address", "localhost:1"]):
        out = tmp_path / "bad"
        assert main(["cableway", "--study", "cf", *SET, *extra, "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and extra[0] in err
        assert not out.exists()
