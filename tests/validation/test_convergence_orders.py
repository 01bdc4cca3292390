"""Observed orders of the static convergence of both formulations on the reference rocker (statics are
cheap, so these run by default), with section 5's functions (validation.convergence).

The reference position (cabin at the left anchor) leaves the statics with no discretisation error to see
(changes below 4e-5 between levels: the order check of the slow studies is off there, below NOISE). With
the cabin at 25 m the deflection under it carries one, and its order is the formulation's:
"""

from __future__ import annotations

import numpy as np
import pytest

from ropeway_spec.scenario import load_scenario
from validation import convergence
from validation.api import run_static
from validation.sections.context import quick

#: The order each study must show on a quantity with a discretisation error above NOISE:
#: galerkin modes 2 (with the residual flexibility the point forces are exact and the self-weight series
#: tail, coefficients ~ 1/n^3, is left: order 2; 1.8 allows the fit's scatter), multibody elements 1 (C1
#: cable elements smooth the kink under the cabin over an element: first order in the element length; 0.8).
#: The multibody step does not enter the statics (asserted unchanged in the slow studies) and the dynamic
#: peaks switch contacts, with no consistent order: no order is asserted for it.
MIN_ORDER = {"galerkin.modes": 1.8, "mbs.elements": 0.8}

#: Relative changes between levels below this carry no observable order: 1/50 of the 0.5 % static
#: convergence tolerance, and 5-50 times the changes measured where the statics are converged (galerkin
#: sheave forces 4e-6..1.4e-5 at the reference position, multibody rocker angle and forces 1e-6..5e-5).
NOISE = 1.0e-4

AT = 25.0


def _study(model, parameter, levels, overrides=()):
    base = load_scenario("reference", [f"cabin.position={AT}", *overrides])
    runs = [run_static(model, base.with_values(**{parameter: v})) for v in levels]
    h = np.array([convergence.resolution(parameter, v, base.rope.span) for v in levels])
    w = np.array([float(np.interp(AT, r.x, r.w)) for r in runs])
    return h, w


def test_galerkin_statics_converge_second_order_in_the_modes_on_a_string():
    # EI = 0, the rope the residual flexibility is exact for (galerkin/residual.py): w under the cabin at
    # 16..256 modes (measured changes 4.7e-4 .. 1.4e-6 of w, order 2.5).
    h, w = _study(
        "galerkin",
        "galerkin.modes",
        convergence.levels("galerkin.modes", False, load_scenario("reference")),
        ["rope.bending_stiffness=0"],
    )
    changes = np.abs(np.diff(w)) / abs(w[-1])
    assert changes[0] > NOISE  # above the noise floor: the order is observable
    order = convergence.observed_order(h, w)
    print(f"galerkin, EI = 0: changes {changes}, order {order:.2f}")
    assert order >= MIN_ORDER["galerkin.modes"]


def test_galerkin_statics_with_bending_converge_only_beyond_a_thousand_modes():
    # With EI = 100 N m^2 (the reference) the modes carry S k^2 + EI k^4 but the residual tail is the
    # string's: the deflection differs from the converged one by about sum over N < n < L sqrt(S/EI)/pi
    # (about 1400) of EI/(S^2 L) per unit force, so its changes grow with N up to there (measured 1.1e-4
    # 128 -> 256, 2.4e-4 256 -> 512 of w). At the default 128 modes w under the cabin is 0.31 % from the
    # 4096-mode value: within the 0.5 % static convergence tolerance, not the "exact up to 2e-6" the
    # residual flexibility gives a string.
    h, w = _study("galerkin", "galerkin.modes", (128, 256, 512, 4096))
    changes = np.abs(np.diff(w[:3])) / abs(w[-1])
    assert changes[1] > changes[0]  # not yet in the asymptotic range
    default = abs(w[0] - w[-1]) / abs(w[-1])
    print(f"galerkin, EI = 100: changes {changes}, 128 modes from 4096: {default:.2e}")
    assert default <= convergence.CONVERGED_TOLERANCE["static"]


def test_multibody_statics_converge_first_order_in_the_element_length():
    # w under the cabin at 50..400 elements (measured changes 1.9 %, 0.66 %, 0.30 %: order 1.3).
    h, w = _study("mbs", "mbs.elements", convergence.levels("mbs.elements", False, load_scenario("reference")))
    changes = np.abs(np.diff(w)) / abs(w[-1])
    assert changes[-1] > NOISE
    order = convergence.observed_order(h, w)
    print(f"mbs: changes {changes}, order {order:.2f}")
    assert order >= MIN_ORDER["mbs.elements"]
    # and the default within the static convergence tolerance of the finest level (measured 0.30 % at 200
    # elements; from the Richardson estimate with the fitted order 1.3 it is 0.51 %, but the galerkin value
    # converged in the modes, -0.0872 m, lies beside the 400-element one, so the fit overshoots here)
    default = load_scenario("reference").mbs.elements
    value = w[list(convergence.levels("mbs.elements", False, load_scenario("reference"))).index(default)]
    assert abs(value - w[-1]) / abs(w[-1]) <= convergence.CONVERGED_TOLERANCE["static"]


@pytest.mark.parametrize("parameter", ["galerkin.modes", "mbs.elements", "mbs.step"])
def test_every_study_includes_the_default_setting(parameter):
    # Section 5's history checks hold the default against the finest level: the default must be a level
    # (and not the finest) of the full study, whatever the defaults become.
    table, key = parameter.split(".")
    default = getattr(getattr(load_scenario("reference"), table), key)
    levels = convergence.levels(parameter, False, load_scenario("reference"))
    assert default in levels and default != levels[-1], (parameter, default, levels)


def test_study_levels_are_factors_of_the_scenario_setting():
    # the reference keeps its levels; a finer default moves its study with it (battery4: 400 elements)
    reference, battery = load_scenario("reference"), load_scenario("battery4")
    assert convergence.levels("galerkin.modes", False, reference) == (16, 32, 64, 128, 256)
    assert convergence.levels("mbs.elements", False, reference) == (50, 100, 200, 400)
    coarse = quick(reference)  # --quick studies about the coarse settings the quick validation runs at
    assert convergence.levels("mbs.step", True, coarse) == pytest.approx((4e-3, 2e-3, 1e-3))
    assert convergence.levels("mbs.elements", True, coarse) == (50, 100, 200)
    assert convergence.levels("galerkin.modes", True, coarse) == (16, 32, 64)
    assert convergence.levels("mbs.elements", False, battery) == (100, 200, 400, 800)
    assert convergence.levels("galerkin.modes", False, load_scenario("line"))[-1] == 512


def test_a_graded_mesh_is_refined_as_a_whole_in_the_element_study():
    graded = load_scenario("battery4", ["mbs.elements=100", "mbs.tower_element_length=0.25"])
    specs = convergence.study_specs("mbs", "mbs.elements", graded, convergence.levels("mbs.elements", False, graded))
    meshes = [(s.scenario.mbs.elements, s.scenario.mbs.tower_element_length) for s in specs]
    assert meshes == [(25, 1.0), (50, 0.5), (100, 0.25), (200, 0.125)]
    uniform = convergence.study_specs("mbs", "mbs.elements", load_scenario("battery4"), (100, 200))
    assert [s.scenario.mbs.tower_element_length for s in uniform] == [0.0, 0.0]
