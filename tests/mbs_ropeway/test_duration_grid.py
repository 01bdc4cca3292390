"""A duration that falls between two output times (regression: the run failed)."""

import numpy as np

from mbs_ropeway.model import simulate
from ropeway_spec.results import output_times
from ropeway_spec.scenario import load_scenario


def test_a_duration_between_outputs_ends_the_run_at_the_last_output():
    # 0.0155 s with outputs every 2 ms and steps of 1 ms: the run once took 16 steps of
    # 0.97 ms, none on the output grid, and stopped with "no sensor data".
    scenario = load_scenario("reference", ["simulation.duration=0.0155", "mbs.elements=40", "cabin.position=20"])
    result = simulate(scenario)
    assert np.array_equal(result.t, output_times(scenario))
    assert result.t[-1] == 0.014
    assert np.all(np.isfinite(result.sheave_forces)) and np.all(result.sheave_forces > 0)
    assert sum(s["steps"] for s in result.solver["segments"]) == 14
