"""Atomic output writing: all files or none."""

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
