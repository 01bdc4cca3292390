"""Convergence over element count and time step, with the observed order.

The default set keeps one cheap study (static deflection under the cabin
against the exact string); the others are ``@pytest.mark.slow``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mbs_ropeway.model import simulate, solve_static
from validation.exact import string_static
from ropeway_spec.scenario import load_scenario

G = 9.81


def _order(coarse: float, middle: float, fine: float, ratio: float = 2.0) -> float:
    """Observed order from three solutions with the parameter halved each time."""
    return math.log(abs(coarse - middle) / abs(middle - fine)) / math.log(ratio)


def _level1_error(elements: int) -> float:
    s = load_scenario("level1", [f"mbs.elements={elements}"])
    st = solve_static(s)
    springs = [(x, y, s.support.contact_stiffness) for x, y in zip(s.support.sheave_x, s.support.sheave_top)]
    w, _ = string_static([25.0], s.rope.span, s.rope.tension, s.rope.mass_per_length, G,
                         springs=springs, loads=[(25.0, s.cabin.mass * G)])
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
    assert abs(errors[1]) < 5e-3  # 100 elements (the default is 200)


@pytest.mark.slow
def test_static_rocker_angle_and_sag_converge_over_elements():
    # Level 3 with the cabin at 25 m: rocker angle and sag at the cabin from
    # 50..400 elements; self-convergence (differences of successive halvings)
    # at least first order, default (100) within 1 % of the 400-element value.
    values = {}
    for n in (50, 100, 200, 400):
        st = solve_static(load_scenario("level3", [f"mbs.elements={n}"]))
        values[n] = (st.rocker_angle, -st.w[np.argmin(np.abs(st.x - 25.0))])
    for k, name in enumerate(("rocker angle", "sag at 25 m")):
        q = [values[n][k] for n in (50, 100, 200, 400)]
        order = _order(q[1], q[2], q[3])
        print(f"{name}: {q}, observed order {order:.2f}")
        assert order > 0.7
        assert abs(q[1] - q[3]) < 1e-2 * abs(q[3])


def _filtered(forces: np.ndarray, samples: int = 25) -> np.ndarray:
    """Moving average over 25 samples = 0.05 s (20 Hz) of each column."""
    kernel = np.ones(samples) / samples
    return np.column_stack([np.convolve(c, kernel, mode="valid") for c in forces.T])


def _dynamic_measures(overrides: list[str]) -> np.ndarray:
    """Peak 20 Hz-filtered sheave forces, peak rocker angle and the rms rope
    deflection under the cabin of the reference run, before x = 90 m (t < 4.5 s:
    near the far anchor the cabin force rings and nothing converges)."""
    run = simulate(load_scenario("reference", overrides))
    early = run.t < 4.5
    forces = _filtered(run.sheave_forces[early]).max(axis=0)
    return np.array([*forces, np.abs(run.rocker_angle[early]).max(),
                     np.sqrt(np.mean(run.rope_w_at_cabin[early] ** 2))])


@pytest.mark.slow
def test_reference_run_converges_over_elements():
    # 50, 100, 200 elements at h = 1e-3: every change must shrink on halving
    # the element length (measured orders 1..4), and the default (100) lies
    # within 1 % of 200 elements (measured: forces 0.1 % / 0.6 %, angle 0.3 %).
    runs = [_dynamic_measures([f"mbs.elements={n}"]) for n in (50, 100, 200)]
    changes = [np.abs(runs[0] - runs[1]), np.abs(runs[1] - runs[2])]
    print(f"elements: measures {np.array(runs)}, observed orders {np.log(changes[0] / changes[1]) / math.log(2)}")
    assert np.all(changes[1] < changes[0])
    assert np.all(np.abs(runs[1] - runs[2]) < 1e-2 * np.abs(runs[2]))


@pytest.mark.slow
def test_reference_run_converges_over_the_step():
    # h = 2e-3, 1e-3, 5e-4 at 100 elements: the filtered forces and the
    # rocker angle change by under 1 % between the default and the finest
    # step, the rms deflection under the cabin by under 0.1 %. The filtered
    # second-sheave force and the rms change by a few newtons / 1e-5 m with no
    # consistent order (contact switching), so only the size is asserted.
    runs = [_dynamic_measures([f"mbs.step={h}"]) for h in (2e-3, 1e-3, 5e-4)]
    changes = [np.abs(runs[0] - runs[1]), np.abs(runs[1] - runs[2])]
    print(f"step: measures {np.array(runs)}, observed orders {np.log(changes[0] / changes[1]) / math.log(2)}")
    assert np.all(np.abs(runs[1] - runs[2])[:3] < 1e-2 * np.abs(runs[2])[:3])
    assert abs(runs[1][3] - runs[2][3]) < 1e-3 * runs[2][3]
