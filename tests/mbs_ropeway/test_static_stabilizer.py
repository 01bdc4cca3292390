"""The static solve's stabilizer (mbs.static_stabilizer): bit for bit where the plain Newton converges, a
solution where it failed.

Measured on the `line` with one cabin at 16 positions from 60 to 420 m: the plain Newton (stabilizer 0) failed
at every load factor at 295, 298, 300, 305 and 310 m (the rope slides freely over 16 frictionless rollers: a
Jacobian nearly singular along the rope); with the stabilizer all 16 solve, the 11 that solved before to the
same forces (0 N apart).
"""

import numpy as np
import pytest

from galerkin.model import solve_static as galerkin_static
from mbs_ropeway.model import solve_static
from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import load_scenario
from validation import metrics


def test_where_the_plain_newton_converges_the_stabilizer_changes_nothing():
    s = load_scenario("reference")
    plain = solve_static(s.with_values(**{"mbs.static_stabilizer": 0.0}))
    stabilized = solve_static(s)
    assert np.array_equal(plain.sheave_forces, stabilized.sheave_forces)
    assert np.array_equal(plain.w, stabilized.w) and plain.rocker_angle == stabilized.rocker_angle
    assert stabilized.solver["stabilizer"] == 1.0e4


def test_the_line_with_one_cabin_mid_span_solves_and_rests_on_the_exact_polygon():
    # the plain Newton failed here (support: "no equilibrium of the turning beams", exit 2); the solution is
    # the frictionless rope's: each roller within 0.7 % of the Galerkin string's force plus the exact gap
    # (tests/validation/test_static_gap.py: the same bound with three cabins)
    s = load_scenario("line", ["cabin.count=1", "cabin.position=300"])
    result = solve_static(s)
    gap = metrics.static_model_gap(s)
    assert gap is not None
    string = galerkin_static(s).sheave_forces
    np.testing.assert_allclose(result.sheave_forces, string + gap.forces, rtol=0.007)


def test_a_negative_stabilizer_is_refused_by_its_key():
    with pytest.raises(ScenarioError, match=r"mbs\.static_stabilizer: must be >= 0"):
        load_scenario("reference", ["mbs.static_stabilizer=-1"])
