"""The default (fast) Exudyn formulation against the earlier one it replaced.

The rope's self-weight and damping as one generic object, sensors stored
at the output step and a reused sparse pattern are the same equations and the
same outputs as a load per element, a damper per node, sensors at every step
and a fresh pattern per factorisation; only the cost differs.
The benchmark shows the cost, these tests the numbers.
"""

from __future__ import annotations

import numpy as np
import pytest

from mbs_ropeway.model import simulate, solve_static
from ropeway_spec.scenario import load_scenario

#: The default Newton settings against the earlier ones are held in
#: test_newton_defaults.py (within 0.5 %); here both runs take the same ones.
NEWTON = ["mbs.newton_rtol=1e-4", "mbs.jacobian_contractivity=0.5"]
EARLIER = [
    "mbs.distributed_forces=per_element",
    "mbs.store_every_step=true",
    "mbs.contact_range=1.5",
    "mbs.reuse_pattern=false",
]


@pytest.mark.parametrize("name", ["level1", "reference"])
def test_static_equilibrium_is_that_of_the_per_element_forces(name):
    fast, earlier = solve_static(load_scenario(name)), solve_static(load_scenario(name, EARLIER))
    # different summation order only: agreement to rounding of the Newton solution
    np.testing.assert_allclose(fast.w, earlier.w, rtol=0, atol=1e-9 * np.max(np.abs(earlier.w)))
    np.testing.assert_allclose(fast.sheave_forces, earlier.sheave_forces, rtol=1e-8)
    assert fast.rocker_angle == pytest.approx(earlier.rocker_angle, rel=1e-7, abs=1e-12)


def test_dynamic_run_is_that_of_the_per_element_forces():
    # 0.1 s of the reference run (50 output times, the cabin on its first
    # elements, damping active): the same time series
    overrides = ["simulation.duration=0.1", *NEWTON]
    fast = simulate(load_scenario("reference", overrides))
    earlier = simulate(load_scenario("reference", overrides + EARLIER))
    np.testing.assert_array_equal(fast.t, earlier.t)
    scale = np.max(np.abs(earlier.sheave_forces))
    np.testing.assert_allclose(fast.sheave_forces, earlier.sheave_forces, rtol=0, atol=1e-7 * scale)
    np.testing.assert_allclose(fast.map_w, earlier.map_w, rtol=0, atol=1e-9 * np.max(np.abs(earlier.map_w)))
    np.testing.assert_allclose(
        fast.rocker_angle, earlier.rocker_angle, rtol=0, atol=1e-7 * np.max(np.abs(earlier.rocker_angle))
    )
