"""``validate`` end to end with the quasi-static stand-ins: a damaged or unwritable cache, a reused folder."""

import dataclasses
import json

import numpy as np
import pytest

from ropeway_spec.family import table
from ropeway_spec.scenario import load_scenario
from validation.api import validate


@pytest.fixture
def fakes(monkeypatch):
    """The stand-in models, and only the sections of the static and the dynamic run (seconds, not minutes)."""
    import validation.api
    from validation.sections import dynamic, static

    for name in ("galerkin", "mbs"):
        monkeypatch.setitem(table(), name, dataclasses.replace(table()[name], module=f"{name}_fake"))
    monkeypatch.setattr(validation.api, "SECTIONS", (static, dynamic))
    from validation.sections import figures

    def no_drawing(folder, name, fig, columns, caption):  # rendering PNGs is most of the time; not tested here
        fig.savefig = lambda path, dpi: path.write_bytes(b"\x89PNG")
        return real_save(folder, name, fig, columns, caption)

    real_save = figures.save
    for module in (static, dynamic):
        monkeypatch.setattr(module, "save", no_drawing)


def _cheap(**values):
    return load_scenario("reference").with_values(**{"simulation.duration": 0.4, **values})


def _checks(out):
    return [
        (c["name"], c["value"], c["reference"], c["passed"])
        for c in json.loads((out / "metrics.json").read_text())["checks"]
    ]


def _damage(cache):
    """Three entries damaged three ways: truncated arrays, garbage scalars, a re-saved altered number."""
    stems = sorted(p.with_suffix("") for p in cache.glob("*.npz"))[:3]
    npz = stems[0].with_suffix(".npz")
    npz.write_bytes(npz.read_bytes()[:100])
    stems[1].with_suffix(".json").write_bytes(b"\x80garbage")
    with np.load(stems[2].with_suffix(".npz")) as arrays:
        data = {k: arrays[k] * (1.5 if arrays[k].dtype.kind == "f" else 1) for k in arrays.files}
    np.savez(stems[2].with_suffix(".npz"), **data)
    return stems


def test_a_damaged_cache_is_reported_and_recomputed_and_the_values_stay(tmp_path, fakes, capsys):
    out = tmp_path / "v"
    validate(_cheap(), out, True, "x", n_workers=1)
    first = _checks(out)
    (out / "stale.csv").write_text("from an older run")
    stems = _damage(out / "cache")
    capsys.readouterr()
    validate(_cheap(), out, True, "x", n_workers=1)
    err = capsys.readouterr().err
    assert _checks(out) == first  # the altered number was not used
    for stem in stems:
        assert err.count(str(stem)) == 1  # each reported once, naming its file
    assert not (out / "stale.csv").exists()  # the folder was replaced as a whole, cache carried over
    assert len(list((out / "cache").glob("*.npz"))) >= 3
    settings = json.loads((out / "metrics.json").read_text())["settings"]
    assert "unusable" in settings["cache problems"]


def test_an_unwritable_cache_warns_at_the_start_and_validity_warnings_reach_the_first_page(tmp_path, fakes, capsys):
    out = tmp_path / "v"
    out.mkdir()
    (out / "cache").write_text("not a folder")  # a cache that cannot be written
    fast = _cheap(**{"cabin.speed": 110.0})  # 0.63 of the wave speed
    report = validate(fast, out, True, "x", n_workers=1)
    err = capsys.readouterr().err
    assert err.count("cannot be written") == 1 and "running without a cache" in err
    assert report.checks and (out / "report.html").exists()
    assert report.validity and all("cabin speed" in w for w in report.validity)
    html = (out / "report.html").read_text()
    assert html.index("cabin speed against the wave speed") < html.index("Summary of checks")
    metrics = json.loads((out / "metrics.json").read_text())
    assert any("cabin speed" in w for w in metrics["warnings"])
