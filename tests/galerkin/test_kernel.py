"""The compiled "modal" steps (galerkin.kernel) give the numbers of the numpy reference steps."""

import dataclasses

import numpy as np
import pytest

from galerkin.model import simulate
from ropeway_spec.scenario import load_scenario

SHORT = ["galerkin.modes=32", "simulation.duration=1.5", "cabin.position=35"]


def _series(result) -> dict[str, np.ndarray]:
    """Every time series of a dynamic result (the arrays of the result dataclass)."""
    return {
        f.name: getattr(result, f.name)
        for f in dataclasses.fields(result)
        if isinstance(getattr(result, f.name), np.ndarray) and getattr(result, f.name).size
    }


@pytest.mark.parametrize(
    "name, overrides",
    [
        ("reference", []),  # the benchmark case: rocker, oscillator cabin, 128 modes, residual flexibility, 5 s
        ("level1", SHORT),  # fixed sheaves with lift-off and touch-down (contact switches)
        ("level2", [*SHORT, "cabin.load=force"]),  # sprung sheaves, the moving weight as a point of R
        ("level3", [*SHORT, "cabin.load=mass"]),  # rocker, the inertial mass
        ("level2", [*SHORT, "galerkin.residual_flexibility=false"]),
        ("liftoff", [*SHORT, "support.contact_damping=2000"]),
        ("bare-string", SHORT),  # no point force to solve for
    ],
)
def test_compiled_steps_match_numpy_steps(name, overrides):
    # Same discrete equations, sums in another order: time series to 1e-9 of each
    # signal's peak (measured 5e-12 at most), the same contact events.
    fast = simulate(load_scenario(name, [*overrides, "galerkin.kernel=numba"]))
    ref = simulate(load_scenario(name, [*overrides, "galerkin.kernel=numpy"]))
    # the compiled loop hands the "mass" cabin (inertia and tail law) to the numpy steps
    expected = "numpy" if "cabin.load=mass" in overrides else "numba"
    assert fast.solver["kernel"] == expected and ref.solver["kernel"] == "numpy"
    for key in ("steps", "contact_events", "event_substeps", "unresolved_switch_steps"):
        assert fast.solver[key] == ref.solver[key], key
    for key, series in _series(ref).items():
        error = np.max(np.abs(_series(fast)[key] - series)) / max(np.max(np.abs(series)), 1e-300)
        assert error < 1e-9, f"{key}: {error:.2e}"


def test_the_mass_cabin_takes_the_numpy_steps_on_a_bare_string():
    # Regression: the compiled loop once stepped the mass's tail coordinate with the
    # oscillator's law, which drove the force to 30x the weight (the validity limits
    # caught it). The force stays near m g, as the numpy steps give it.
    scenario = load_scenario("bare-string", ["cabin.load=mass", "simulation.duration=0.3", "galerkin.modes=16"])
    fast = simulate(scenario)
    ref = simulate(scenario.with_values(**{"galerkin.kernel": "numpy"}))
    assert fast.solver["kernel"] == "numpy"
    assert np.array_equal(fast.cabin_force, ref.cabin_force)
    assert np.max(fast.cabin_force) < 1.5 * scenario.cabin.mass * scenario.simulation.gravity
