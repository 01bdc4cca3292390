"""support.pivot_damping: a rotational damper at the rocker pivot in both formulations."""

from __future__ import annotations

import numpy as np
import pytest

from galerkin import static as galerkin_static
from galerkin.system import build
from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import load_scenario
from validation.api import run


def rocker_eigenvalue(scenario) -> complex:
    """The rocker-dominated eigenvalue of the Galerkin system linearised at its static equilibrium (no cabin)."""
    bare = scenario.with_values(**{"cabin.load": "none", "galerkin.solver": "Radau"})
    system = build(bare)
    state = galerkin_static.solve(system)
    y0 = np.concatenate([state.T, state.z, np.zeros(system.n + system.nz)])
    values, vectors = np.linalg.eig(system.jacobian(on_rope=False)(0.0, y0))
    a = scenario.support.half_spacing
    share = (
        np.abs(vectors[system.n]) * a / (np.abs(vectors[system.n]) * a + np.linalg.norm(vectors[: system.n], axis=0))
    )
    return complex(values[int(np.argmax(np.where(values.imag > 0, share, 0.0)))])


def test_free_decay_of_the_rocker_is_c_over_2j():
    # A light rope leaves the rocker a one-degree-of-freedom oscillator J phi'' + c phi' + k phi = 0 on the
    # rope's stiffness: its free decay rate is c / (2 J), J the inertia about the pivot.
    base = load_scenario("reference", ["galerkin.modes=32", "rope.damping=0", "rope.mass_per_length=0.05"])
    for c in (5.0e3, 2.0e4):
        scenario = base.with_values(**{"support.pivot_damping": c})
        rate = -rocker_eigenvalue(scenario).real
        assert rate == pytest.approx(c / (2 * scenario.support.pivot_inertia), rel=0.03)
    assert abs(rocker_eigenvalue(base).real) < 1e-9  # no damper, no rope damping: no decay


def _change(model: str, extra: list[str]) -> np.ndarray:
    """Rocker angle with a strong pivot damper minus without, t <= 0.5 s (cabin on the tower)."""
    common = ["galerkin.modes=16", "cabin.speed=40", "cabin.position=30", "simulation.duration=0.5", *extra]
    angles = [
        run(model, load_scenario("reference", [*common, f"support.pivot_damping={c}"])).rocker_angle
        for c in (0.0, 3.0e4)
    ]
    return angles[1] - angles[0]


def test_the_damper_changes_both_models_alike():
    galerkin, mbs = _change("galerkin", []), _change("mbs", ["mbs.elements=60"])
    scale = np.max(np.abs(galerkin))
    assert scale > 5e-4  # the damper acts (rad)
    # 60 elements and 16 modes are coarse (validation: the rocker angle is within 5 % at 100 elements); a
    # damper missing, of the wrong sign or twice as strong in one model is off by 100 %
    assert np.max(np.abs(mbs - galerkin)) < 0.15 * scale


def test_pivot_damping_is_checked_and_rocker_only():
    with pytest.raises(ScenarioError, match="support.pivot_damping: must be >= 0"):
        load_scenario("reference", ["support.pivot_damping=-1"])
    with pytest.raises(ScenarioError, match="support.pivot_damping: not used by support type 'fixed'"):
        load_scenario("level1", ["support.pivot_damping=10"])
