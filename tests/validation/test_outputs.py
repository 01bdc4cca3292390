"""Atomic output writing: all files or none."""

from pathlib import Path

import pytest

from validation.outputs import staged_output, write_csv


def test_staged_output_moves_files_in_on_success(tmp_path):
    out = tmp_path / "run"
    with staged_output(out) as stage:
        write_csv(stage / "a.csv", {"t": [0.0, 1.0], "w": [0.5, -0.25]})
        assert not out.exists()  # nothing visible before the block ends
    assert (out / "a.csv").read_text().splitlines() == ["t,w", "0,0.5", "1,-0.25"]
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # staging folder gone


def test_staged_output_leaves_nothing_on_failure(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(RuntimeError):
        with staged_output(out) as stage:
            (stage / "half.json").write_text("{")
            raise RuntimeError("solver blew up")
    assert list(tmp_path.iterdir()) == []


def test_a_relative_output_folder_gets_an_absolute_stage(tmp_path, monkeypatch):
    # The README's commands write to the relative default results/...; paths
    # that sections build on the stage must not depend on the cwd (a relative
    # stage once got joined twice when the report embedded its figures).
    monkeypatch.chdir(tmp_path)
    with staged_output(Path("results") / "run") as stage:
        assert stage.is_absolute()
        (stage / "a.txt").write_text("x")
    assert (tmp_path / "results" / "run" / "a.txt").read_text() == "x"
