"""The compiled right-hand side (galerkin.rhs_kernel) gives the numbers of RopeSystem.rhs, its numpy reference."""

import numpy as np
import pytest

from galerkin import rhs_kernel
from galerkin import static as static_solver
from galerkin.integrators import segments
from galerkin.model import simulate
from galerkin.system import build
from ropeway_spec.scenario import load_scenario

IVP = ["galerkin.solver=DOP853"]

CASES = [
    ("battery4", []),  # a two-level tree, the normal push
    ("battery8-hold-down", []),  # three levels, rollers over the rope
    ("towers2", []),  # a fixed tower and a rocker on one rope
    ("cabins2", []),  # two cabins: rows that come and go per segment
    ("level2", IVP),  # sprung sheaves
    ("reference", [*IVP, "cabin.load=mass"]),  # the tail mass (rigid law)
    ("reference", [*IVP, "cabin.load=force", "support.contact_damping=2000"]),  # damping on sliding contacts
    ("battery4", ["galerkin.roller_push=vertical", "galerkin.residual_flexibility=false"]),
    # the stepped tension: the modes about xi, the full mass matrix, heights above the reference line
    ("line", ["galerkin.horizontal_tension=stepped", "galerkin.modes=64"]),
    ("towers2", ["galerkin.horizontal_tension=stepped"]),  # a fixed tower steps it too (level: F t small)
    (
        "reference",
        [
            *IVP,
            "galerkin.roller_push=normal",
            "galerkin.horizontal_tension=stepped",
            "support.contact_damping=2000",
            "cabin.load=force",
        ],
    ),  # damped contacts sliding on a rocker
]


def _states(system, y0, rng, count):
    """The equilibrium and states scattered about it (1 % of the largest coordinate, rates of 0.1)."""
    scale = np.max(np.abs(y0))
    for trial in range(count):
        y = y0 + (trial > 0) * rng.normal(size=y0.size) * 1e-2 * scale
        y[y.size // 2 :] += (trial > 0) * rng.normal(size=y0.size // 2) * 0.1
        yield y


@pytest.mark.parametrize("name, overrides", CASES)
def test_compiled_right_hand_side_is_the_numpy_one(name, overrides):
    # The same equations with sums in another order and recurrence shapes (1e-14): every
    # component within 1e-11 of the largest (measured 1e-12 at most), on every segment,
    # at the equilibrium and at scattered states where contacts open and close.
    scenario = load_scenario(name, overrides)
    system, state = static_solver.equilibrium(build(scenario))
    assert rhs_kernel.supported(system)
    y0 = np.concatenate([state.T, state.z, np.zeros(system.n + system.nz)])
    rng = np.random.default_rng(7)
    for t0, t1, on in segments(system, scenario.simulation.duration):
        reference, compiled = system.rhs(on), rhs_kernel.compiled_rhs(system, on)
        for y in _states(system, y0, rng, 12):
            t = t0 + (t1 - t0) * rng.random()
            expected = reference(t, y)
            np.testing.assert_allclose(compiled(t, y), expected, rtol=0, atol=1e-11 * np.max(np.abs(expected)))


def test_a_battery_run_is_the_numpy_run():
    # 0.2 s of battery4 on DOP853: the same adaptive steps, the outputs within 1e-8 of each
    # signal's peak (rounding can move an accepted step by an ulp, no more).
    overrides = ["simulation.duration=0.2", "galerkin.solver=DOP853"]
    fast = simulate(load_scenario("battery4", [*overrides, "galerkin.kernel=numba"]))
    ref = simulate(load_scenario("battery4", [*overrides, "galerkin.kernel=numpy"]))
    for name in ("sheave_forces", "beam_angles", "map_w", "probe_w"):
        a, b = np.asarray(getattr(fast, name)), np.asarray(getattr(ref, name))
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-8 * np.max(np.abs(b)), err_msg=name)


@pytest.mark.parametrize(
    "name, overrides",
    [("carriage", []), ("reference", [*IVP, "cabin.load=mass", "galerkin.residual_flexibility=false"])],
)
def test_the_carriage_and_the_plain_mass_keep_the_numpy_right_hand_side(name, overrides):
    assert not rhs_kernel.supported(build(load_scenario(name, overrides)))


def test_an_unsettled_active_set_goes_to_the_numpy_path(monkeypatch):
    scenario = load_scenario("battery4")
    system, state = static_solver.equilibrium(build(scenario))
    y = np.concatenate([state.T, state.z, np.zeros(system.n + system.nz)])
    monkeypatch.setattr(rhs_kernel, "evaluate", lambda *args: False)
    np.testing.assert_array_equal(rhs_kernel.compiled_rhs(system, True)(0.1, y), system.rhs(True)(0.1, y))
