"""The run cache: a stored result comes back identical; the key follows the scenario."""

import numpy as np
import synthetic

from ropeway_spec.scenario import load_scenario
from validation.cache import RunCache, RunSpec


def test_dynamic_result_round_trips_exactly(tmp_path):
    cache = RunCache(tmp_path)
    spec = RunSpec("galerkin", "dynamic", load_scenario("reference"))
    original = synthetic.dynamic(1.0, model="galerkin")
    assert cache.load(spec) is None
    cache.store(spec, original)
    back = cache.load(spec)
    for name in ("t", "rope_w_at_cabin", "sheave_forces", "probe_w", "map_w", "rocker_angle"):
        assert np.array_equal(getattr(back, name), getattr(original, name))
    assert np.array_equal(back.static.w, original.static.w)
    assert back.static.rocker_angle == original.static.rocker_angle and back.model == "galerkin"


def test_key_changes_with_any_setting_model_or_kind():
    base = load_scenario("reference")
    key = RunSpec("galerkin", "dynamic", base).key()
    assert key == RunSpec("galerkin", "dynamic", load_scenario("reference")).key()
    assert key != RunSpec("galerkin", "dynamic", base.with_values(**{"galerkin.modes": 65})).key()
    assert key != RunSpec("mbs", "dynamic", base).key()
    assert key != RunSpec("galerkin", "static", base).key()


def test_key_ignores_the_other_formulations_settings_table():
    # a model never reads the other family's table: a change to [mbs] keeps the Galerkin runs, and back
    base = load_scenario("reference")
    other_mbs = base.with_values(**{"mbs.newton_rtol": 1e-6})
    other_galerkin = base.with_values(**{"galerkin.modes": 65})
    assert RunSpec("galerkin", "dynamic", base).key() == RunSpec("galerkin", "dynamic", other_mbs).key()
    assert RunSpec("mbs", "dynamic", base).key() != RunSpec("mbs", "dynamic", other_mbs).key()
    assert RunSpec("mbs", "static", base).key() == RunSpec("mbs", "static", other_galerkin).key()
    # the shared tables still count for both
    loaded = base.with_values(**{"rope.tension": base.rope.tension * 1.01})
    assert RunSpec("galerkin", "dynamic", base).key() != RunSpec("galerkin", "dynamic", loaded).key()
