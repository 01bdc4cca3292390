"""String frequencies from Exudyn's eigenvalues of the linearised rope."""

from __future__ import annotations

import math

import exudyn as exu
import numpy as np
import pytest

from mbs_ropeway import integrators as solvers
from mbs_ropeway.static import equilibrate, restart_from_current
from mbs_ropeway.system import build
from ropeway_spec.scenario import load_scenario
from validation.exact import string_frequencies


def _frequencies(anchor: str, count: int) -> tuple[np.ndarray, object]:
    # gravity ~ 0: the straight pretensioned rope, whose transverse modes are
    # the pinned string's (with the EI correction of exact.string_frequencies)
    s = load_scenario("bare-string", ["cabin.load=none", "simulation.gravity=1e-6", f"rope.right_anchor={anchor}"])
    system = build(s)
    equilibrate(system)
    restart_from_current(system.mbs)
    f, _ = exu.solver.ComputeODE2Eigenvalues(
        system.mbs,
        solvers.static_settings(s.mbs),
        useSparseSolver=False,
        numberOfEigenvalues=count,
        convert2Frequencies=True,
    )
    return np.asarray(f), s


@pytest.mark.parametrize("anchor, axial_quarters", [("counterweight", 1), ("fixed", 2)])
def test_string_frequencies_and_axial_mode(anchor, axial_quarters):
    # 100 cubic elements resolve mode 10 (10 elements per half wave) to well
    # under 1e-4 (measured 1e-5); the tolerance is 1e-4 of f_n = n c / 2L.
    f, s = _frequencies(anchor, 24)  # transverse up to 21 Hz, above the axial mode
    rope = s.rope
    exact = string_frequencies(np.arange(1, 11), rope.span, rope.tension, rope.mass_per_length, rope.bending_stiffness)
    np.testing.assert_allclose(f[:10], exact, rtol=1e-4)
    c = math.sqrt(rope.tension / rope.mass_per_length)
    assert f[0] == pytest.approx(c / (2 * rope.span), rel=1e-4)
    # The first axial mode: a quarter wave with the free counterweight end,
    # a half wave between fixed anchors, sqrt(EA / mu) / (4 L) x quarters.
    axial = axial_quarters * math.sqrt(rope.axial_stiffness / rope.mass_per_length) / (4 * rope.span)
    assert np.min(np.abs(f - axial)) < 1e-3 * axial
