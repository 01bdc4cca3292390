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
        ("level3", [*SHORT, "cabin.load=mass"]),  # rocker, the mass on the residual tail (its law R F = y_c - w_N)
        ("reference", ["cabin.load=mass"]),  # the validation's mass variant: from the left anchor (no force there)
        ("level3", [*SHORT, "cabin.load=mass", "galerkin.residual_flexibility=false"]),  # the inertial mass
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
    # the compiled loop hands the plain-series mass (its inertia) to the numpy steps
    expected = (
        "numpy" if "galerkin.residual_flexibility=false" in overrides and "cabin.load=mass" in overrides else "numba"
    )
    assert fast.solver["kernel"] == expected and ref.solver["kernel"] == "numpy"
    for key in ("steps", "contact_events", "event_substeps", "unresolved_switch_steps"):
        assert fast.solver[key] == ref.solver[key], key
    for key, series in _series(ref).items():
        error = np.max(np.abs(_series(fast)[key] - series)) / max(np.max(np.abs(series)), 1e-300)
        assert error < 1e-9, f"{key}: {error:.2e}"


def test_the_tail_mass_on_a_bare_string_keeps_its_weight_in_the_compiled_steps():
    # Regression: the compiled loop once stepped the mass's tail coordinate with the
    # oscillator's law, which drove the force to 30x the weight (the validity limits
    # caught it). With the tail's own law (no force of its own while on the rope, none
    # on an anchor) the compiled steps give the numpy steps' force, near m g.
    scenario = load_scenario("bare-string", ["cabin.load=mass", "simulation.duration=0.3", "galerkin.modes=16"])
    fast = simulate(scenario)
    ref = simulate(scenario.with_values(**{"galerkin.kernel": "numpy"}))
    assert fast.solver["kernel"] == "numba"
    assert np.max(np.abs(fast.cabin_force - ref.cabin_force)) <= 1e-9 * np.max(np.abs(ref.cabin_force))
    assert np.max(fast.cabin_force) < 1.5 * scenario.cabin.mass * scenario.simulation.gravity


def _operators(name: str, overrides: list[str]):
    """The modal integrator's operators of a scenario's run (its static state as the start)."""
    from galerkin import modal, static
    from galerkin.marcher import build_operators
    from galerkin.system import build

    scenario = load_scenario(name, overrides)
    system, state = static.equilibrium(build(scenario))
    h = modal.step_length(scenario.galerkin, scenario.simulation.output_step, system)
    phi0 = float(state.z[0]) if system.tower.kind == "rocker" else 0.0
    return build_operators(system, h, modal.LEVELS, phi0), state


@pytest.mark.parametrize("name", ["reference", "level2"])
def test_compiled_propagators_match_the_numpy_ones(name):
    # The compiled path builds the propagators of its split steps (a contact switch or a pass
    # inside a step) itself: galerkin.marcher.build_propagation's numbers to rounding, for the
    # plain step and pieces of it, over every kind of oscillator (modes, the sprung sheaves or
    # the rocker, the cabin's free coordinate). Each entry is measured against the largest of
    # its row over the oscillators: the weights of the highest input levels are Hermite sums
    # of terms near 1/h^7 that cancel to 1e-19, so both computations carry rounding there
    # (measured 9e-8 of the row at most, 1e-13 on the short pieces); the runs themselves agree
    # to 1e-9 of every signal (test_compiled_steps_match_numpy_steps).
    from galerkin import kernel
    from galerkin.marcher import build_propagation

    ops, _ = _operators(name, ["galerkin.modes=32"])
    for tau in (ops.step, 1e-7 * ops.step, 0.37 * ops.step, 2.5 * ops.step):
        fast = kernel.propagation_arrays(ops, tau)
        prop = build_propagation(ops, tau)  # oscillator-first: the compiled layout has the oscillators last
        ref = [np.moveaxis(a, 0, -1) for a in (prop.full, prop.predictor, prop.gains)]
        for a, b in zip(fast, ref):
            row = np.max(np.abs(b), axis=-1, keepdims=True)
            assert np.all(np.abs(a - b) <= 1e-6 * row), tau


@pytest.mark.parametrize("name, touching", [("reference", None), ("level1", None), ("level1", [True, False, True])])
def test_compiled_levels_at_a_known_state_match_numpy(name, touching):
    # The levels after a switch, a pass or the cabin's exit (galerkin.marcher.levels_at) come
    # from the compiled twin in the compiled path: inputs, forces and penetrations to 1e-9 of
    # their peaks, the same contacts in force (found touching, or given).
    from galerkin import kernel
    from galerkin.marcher import levels_at

    ops, state = _operators(name, ["galerkin.modes=32"])
    no = ops.layout.oscillators
    rng = np.random.default_rng(3)
    q = np.concatenate([state.T, state.z])  # the static state, set in motion below
    assert len(q) == no
    v = 1e-2 * rng.standard_normal(no)
    active = None if touching is None else np.array(touching[: ops.layout.forces], bool)
    ref = levels_at(ops, 0.4, q, v, active)
    U, act, F, P = kernel.known_levels(kernel.constants(ops), 0.4, ops.system.cabin.exit_time, q, v, active)
    assert np.array_equal(act, ref.active)
    for fast, slow in ((U, ref.inputs), (F, ref.forces), (P, ref.penetrations)):
        assert np.max(np.abs(fast - slow)) <= 1e-9 * max(np.max(np.abs(slow)), 1e-300)
