"""The cache is only a cache: a damaged entry is reported once, deleted and recomputed."""

import json

import numpy as np
import pytest
import synthetic

from ropeway_spec.scenario import load_scenario
from validation.cache import RunCache, RunSpec

SPEC = RunSpec("galerkin", "dynamic", load_scenario("reference"))


def _stored(tmp_path):
    notes = []
    cache = RunCache(tmp_path, warn=notes.append)
    cache.store(SPEC, synthetic.dynamic(1.0, model="galerkin"))
    stem = tmp_path / SPEC.key()
    return cache, stem, notes


def _truncate_npz(stem):
    data = stem.with_suffix(".npz").read_bytes()
    stem.with_suffix(".npz").write_bytes(data[: len(data) // 2])


def _garbage_json(stem):
    stem.with_suffix(".json").write_bytes(b"\xff\xfe garbage \x00")


def _altered_number(stem):
    # a well-formed entry whose arrays were changed and re-saved: only the seal can tell
    with np.load(stem.with_suffix(".npz")) as arrays:
        data = {name: arrays[name] for name in arrays.files}
    data["sheave_forces"] = data["sheave_forces"] * 1.01
    with open(stem.with_suffix(".npz"), "wb") as handle:
        np.savez(handle, **data)


def _altered_scalar(stem):
    meta = json.loads(stem.with_suffix(".json").read_text())
    meta["wall_time_s"] = 123.0
    stem.with_suffix(".json").write_text(json.dumps(meta))


def _other_key(stem):
    meta = json.loads(stem.with_suffix(".json").read_text())
    meta["entry"]["key"] = "0" * 24
    stem.with_suffix(".json").write_text(json.dumps(meta))


@pytest.mark.parametrize("damage", [_truncate_npz, _garbage_json, _altered_number, _altered_scalar, _other_key])
def test_a_damaged_entry_is_reported_once_deleted_and_recomputed(tmp_path, damage):
    cache, stem, notes = _stored(tmp_path)
    assert cache.load(SPEC) is not None and notes == []
    damage(stem)
    assert cache.load(SPEC) is None  # recomputed by the caller
    assert len(notes) == 1 and str(stem) in notes[0] and "\n" not in notes[0]
    assert not stem.with_suffix(".npz").exists() and not stem.with_suffix(".json").exists()
    assert cache.load(SPEC) is None and len(notes) == 1  # reported once
    cache.store(SPEC, synthetic.dynamic(1.0, model="galerkin"))
    assert cache.load(SPEC) is not None and len(notes) == 1


def test_an_unwritable_cache_is_reported_at_the_start_and_the_run_goes_on_without_it(tmp_path):
    blocker = tmp_path / "cache"
    blocker.write_text("a file where the cache folder should be")
    notes = []
    cache = RunCache(blocker, warn=notes.append)
    assert cache.folder is None and len(notes) == 1 and str(blocker) in notes[0]
    cache.store(SPEC, synthetic.dynamic(1.0, model="galerkin"))  # no error: no cache
    assert cache.load(SPEC) is None


def test_a_copy_of_a_builtin_under_another_name_has_its_hash_and_key(tmp_path):
    from ropeway_spec.scenario import BUILTIN_FOLDER

    copy = tmp_path / "my-copy.toml"
    copy.write_bytes((BUILTIN_FOLDER / "reference.toml").read_bytes())
    mine, builtin = load_scenario(copy), load_scenario("reference")
    assert mine.name == "my-copy" and mine.hash() == builtin.hash()
    assert RunSpec("mbs", "static", mine).key() == RunSpec("mbs", "static", builtin).key()
    assert mine.hash() != load_scenario(copy, ["cabin.mass=401"]).hash()
