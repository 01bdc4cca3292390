"""The sparse LU reusing its analysed pattern (mbs.reuse_pattern, the default) is the same run.

Exudyn analyses the Jacobian's sparsity once and refactors on that pattern;
the numbers are those of a fresh analysis per factorisation up to rounding.
"""

from __future__ import annotations

import numpy as np

from mbs_ropeway.model import simulate
from ropeway_spec.scenario import load_scenario


def test_the_reused_pattern_gives_the_run_of_a_fresh_one():
    # 1 s of the reference run: sheave forces and rocker angle within 1e-9 of their peaks
    overrides = ["simulation.duration=1.0"]
    new = simulate(load_scenario("reference", overrides))
    old = simulate(load_scenario("reference", overrides + ["mbs.reuse_pattern=false"]))
    np.testing.assert_array_equal(new.t, old.t)
    scale = np.max(np.abs(old.sheave_forces))
    np.testing.assert_allclose(new.sheave_forces, old.sheave_forces, rtol=0, atol=1e-9 * scale)
    angle = np.max(np.abs(old.rocker_angle))
    np.testing.assert_allclose(new.rocker_angle, old.rocker_angle, rtol=0, atol=1e-9 * angle)
