"""Output folders are replaced as a whole; file-system faults are found before any solving."""

import os
import sys

import pytest

from ropeway_spec.errors import ScenarioError
from validation import outputs
from validation.outputs import check_out, staged_output


def _names(folder):
    return sorted(p.name for p in folder.iterdir())


def test_a_reused_folder_keeps_no_stale_file(tmp_path):
    out = tmp_path / "run"
    with staged_output(out) as stage:
        (stage / "timeseries.csv").write_text("old")
        (stage / "summary.json").write_text("old")
    with staged_output(out) as stage:
        (stage / "summary.json").write_text("new")
    assert _names(out) == ["summary.json"] and (out / "summary.json").read_text() == "new"
    assert _names(tmp_path) == ["run"]  # no stage, no old copy left beside it


def test_the_cache_is_carried_over_and_the_old_folder_survives_a_failed_run(tmp_path):
    out = tmp_path / "v"
    with staged_output(out, keep=("cache",)) as stage:
        (out / "cache").mkdir(parents=True)  # the cache lives in the real folder during the run
        (out / "cache" / "k.json").write_text("{}")
        (stage / "report.md").write_text("first")
    assert _names(out) == ["cache", "report.md"]
    with pytest.raises(KeyboardInterrupt):
        with staged_output(out, keep=("cache",)) as stage:
            (stage / "report.md").write_text("half")
            raise KeyboardInterrupt
    assert (out / "report.md").read_text() == "first" and (out / "cache" / "k.json").exists()
    assert _names(tmp_path) == ["v"]


def test_a_failed_swap_gives_the_carried_entries_back(tmp_path, monkeypatch):
    out = tmp_path / "v"
    (out / "cache").mkdir(parents=True)
    (out / "report.md").write_text("old")

    def broken(stage, target):
        raise OSError("disk gone")

    monkeypatch.setattr(outputs, "_swap", broken)
    with pytest.raises(OSError):
        with staged_output(out, keep=("cache",)) as stage:
            (stage / "report.md").write_text("new")
    assert _names(out) == ["cache", "report.md"] and (out / "report.md").read_text() == "old"
    assert _names(tmp_path) == ["v"]


def test_the_two_rename_fallback_replaces_as_a_whole(tmp_path, monkeypatch):
    monkeypatch.setattr(outputs, "_exchange", lambda a, b: False)  # a system without renameat2
    out = tmp_path / "run"
    for text in ("a", "b"):
        with staged_output(out) as stage:
            (stage / f"{text}.txt").write_text(text)
    assert _names(out) == ["b.txt"] and _names(tmp_path) == ["run"]


def test_parent_folders_made_for_a_failed_run_are_removed(tmp_path):
    out = tmp_path / "deep" / "er" / "run"
    with pytest.raises(RuntimeError):
        with staged_output(out) as stage:
            (stage / "static.json").write_text("{")
            raise RuntimeError("solver blew up")
    assert list(tmp_path.iterdir()) == []


def test_bad_input_inside_the_block_leaves_no_new_folder(tmp_path):
    out = tmp_path / "v"
    with pytest.raises(ScenarioError):
        with staged_output(out, keep=("cache",)):
            (out / "cache").mkdir(parents=True)  # a cache opened before a model refused the scenario
            raise ScenarioError("support: the rocker has no static equilibrium")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("below, words", [("", "exists and is not a directory"), ("sub", "is not a directory")])
def test_out_that_is_a_file_is_refused(tmp_path, below, words):
    (tmp_path / "f").write_text("x")
    out = tmp_path / "f" / below if below else tmp_path / "f"
    with pytest.raises(ScenarioError, match=words) as info:
        check_out(out)
    assert "\n" not in str(info.value) and str(out) in str(info.value)


def test_out_in_a_read_only_folder_is_refused(tmp_path, monkeypatch):
    # Tests may run as root, which ignores permission bits: the check asks os.access, faked here.
    locked = tmp_path / "locked"
    locked.mkdir()
    real = os.access
    monkeypatch.setattr(outputs.os, "access", lambda p, mode: False if str(p) == str(locked) else real(p, mode))
    with pytest.raises(ScenarioError, match="is not writable"):
        check_out(locked / "run")
    with pytest.raises(ScenarioError, match="the folder is not writable"):
        check_out(locked)
    check_out(tmp_path / "fine" / "run")  # a missing folder below a writable one is fine


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="renameat2 exchange is Linux only")
def test_on_linux_the_swap_is_one_exchanging_rename(tmp_path, monkeypatch):
    out = tmp_path / "run"
    with staged_output(out) as stage:
        (stage / "a.txt").write_text("a")

    def no_plain_rename(*args):
        raise AssertionError("a plain rename was used: the folder was missing for a moment")

    monkeypatch.setattr(outputs.os, "rename", no_plain_rename)
    with staged_output(out) as stage:
        (stage / "b.txt").write_text("b")
    assert _names(out) == ["b.txt"] and _names(tmp_path) == ["run"]
