"""Convergence over element count, with the observed order.

The default set keeps one cheap study (static deflection under the cabin
against the exact string); the static rocker study is ``@pytest.mark.slow``.
The reference run's convergence over elements and step is the slow
tests/validation/test_convergence_slow.py (section 5's studies, the README's
claims, runs shared with the reference validation).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mbs_ropeway.model import solve_static
from ropeway_spec.scenario import load_scenario
from validation.exact import string_static

G = 9.81


def _order(coarse: float, middle: float, fine: float, ratio: float = 2.0) -> float:
    """Observed order from three solutions with the parameter halved each time."""
    return math.log(abs(coarse - middle) / abs(middle - fine)) / math.log(ratio)


def _level1_error(elements: int) -> float:
    s = load_scenario("level1", [f"mbs.elements={elements}"])
    st = solve_static(s)
    springs = [(x, y, s.support.contact_stiffness) for x, y in zip(s.support.sheave_x, s.support.sheave_top)]
    w, _ = string_static(
        [25.0],
        s.rope.span,
        s.rope.tension,
        s.rope.mass_per_length,
        G,
        springs=springs,
        loads=[(25.0, s.cabin.mass * G)],
    )
    return float(st.w[np.argmin(np.abs(st.x - 25.0))] - w[0]) / abs(w[0])


def test_static_deflection_under_cabin_converges_first_order():
    # The rope kinks under the cabin, which C1 cable elements can only smooth
    # over their length: the error is first order in the element length
    # (measured -0.82 %, -0.35 %, -0.19 % for 50, 100, 200 elements; orders
    # 1.2 and 0.9 against the exact string).
    errors = [_level1_error(n) for n in (50, 100, 200)]
    orders = [math.log(errors[i] / errors[i + 1]) / math.log(2) for i in range(2)]
    print(f"level-1 w(25 m) errors {errors}, observed orders {orders}")
    assert abs(errors[0]) > abs(errors[1]) > abs(errors[2])
    assert all(0.7 < p < 1.6 for p in orders)
    assert abs(errors[1]) < 3.55e-3  # 100 elements: the README's 0.35 % to its digits (measured -0.35 %)


@pytest.mark.slow
def test_static_rocker_angle_and_sag_converge_over_elements():
    # Level 3 with the cabin at 25 m: rocker angle and sag at the cabin from
    # 50..400 elements; self-convergence (differences of successive halvings)
    # at least first order, the default (200) within the static convergence
    # tolerance (0.5 %) of the 400-element value.
    from validation.convergence import CONVERGED_TOLERANCE

    default = load_scenario("level3").mbs.elements
    values = {}
    for n in (50, 100, 200, 400):
        st = solve_static(load_scenario("level3", [f"mbs.elements={n}"]))
        values[n] = (st.rocker_angle, -st.w[np.argmin(np.abs(st.x - 25.0))])
    for k, name in enumerate(("rocker angle", "sag at 25 m")):
        q = [values[n][k] for n in (50, 100, 200, 400)]
        order = _order(q[1], q[2], q[3])
        print(f"{name}: {q}, observed order {order:.2f}")
        # with the settled hinges the rocker angle no longer depends on the mesh: 100..400 elements within
        # 1.2e-6 of it (steps of 3e-9 rad, the settling's noise), where no order can be observed
        assert order > 0.7 or abs(q[1] - q[3]) < 1e-5 * abs(q[3])
        assert abs(values[default][k] - q[3]) < CONVERGED_TOLERANCE["static"] * abs(q[3])
