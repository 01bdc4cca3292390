"""The default Newton settings against the earlier ones on the reference run.

A looser tolerance (2e-4 instead of 1e-4) and a new Jacobian below
contractivity 0.3 (instead of 0.5) stop each step's modified Newton at a
slightly different point: the 20 Hz filtered sheave forces and the rocker
angle stay within 0.5 % of their peaks (measured over the whole run: 0.22 %
and 0.31 % for the two sheaves, 0.09 % for the rocker).
"""

from __future__ import annotations

import numpy as np
import pytest

from mbs_ropeway.model import simulate
from ropeway_spec.scenario import load_scenario
from validation.filters import lowpass

EARLIER = ["mbs.newton_rtol=1e-4", "mbs.jacobian_contractivity=0.5", "mbs.reuse_pattern=false"]
#: The claim: largest difference over the peak.
CLAIM = 5.0e-3


def _largest_differences(overrides: list[str]) -> tuple[np.ndarray, float]:
    """Per sheave the largest difference of the filtered force, and of the
    rocker angle, over the earlier run's peaks (1)."""
    new = simulate(load_scenario("reference", overrides))
    old = simulate(load_scenario("reference", overrides + EARLIER))
    np.testing.assert_array_equal(new.t, old.t)
    f_new, f_old = lowpass(new.t, new.sheave_forces), lowpass(old.t, old.sheave_forces)
    forces = np.max(np.abs(f_new - f_old), axis=0) / np.max(np.abs(f_old), axis=0)
    angle = np.max(np.abs(new.rocker_angle - old.rocker_angle)) / np.max(np.abs(old.rocker_angle))
    return forces, float(angle)


def test_first_sheave_crossing_within_the_claim():
    # 3 s: the cabin from the left anchor over the first sheave (50 m at 2.5 s)
    forces, angle = _largest_differences(["simulation.duration=3.0"])
    assert np.all(forces < CLAIM) and angle < CLAIM, (forces, angle)


@pytest.mark.slow
def test_reference_run_within_the_claim():
    forces, angle = _largest_differences([])
    assert np.all(forces < CLAIM) and angle < CLAIM, (forces, angle)
