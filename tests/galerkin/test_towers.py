"""Several towers on one rope in the Galerkin model: the exact string polygon with every beam in moment
balance, and towers that are one tower split in two give that tower's numbers."""

import numpy as np
import pytest
from towers_cases import POSITIONS, fixed_and_rocker, two_batteries

from galerkin.model import simulate, solve_static
from galerkin.static import solve
from galerkin.system import build
from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import from_dict, load_scenario
from validation.metrics import exact_towers

#: EI = 0 and the residual flexibility: the string's statics up to the self-weight's series tail. 128 modes:
#: at 64 the two fixed sheaves 1.5 m apart are 4e-5 off (the tail of the self-weight series), 128: 3e-6.
EXACT = ["rope.bending_stiffness=0", "galerkin.modes=128"]


@pytest.mark.parametrize("case", [fixed_and_rocker, two_batteries])
@pytest.mark.parametrize("position", POSITIONS)
def test_towers_statics_against_the_exact_string_polygon(case, position):
    # Measured (128 modes, EI = 0): sheave forces within 2.8e-6 of each sheave's own (fixed + rocker; two
    # batteries 7e-8), beam angles within 6e-6 of the largest, contact points within 1.3e-7 m.
    # Tolerances: 1e-5 in the forces, 1e-4 in the angles, 1e-6 m.
    s = case(position, EXACT)
    angles, forces, points = exact_towers(s)
    st = solve_static(s)
    assert st.sheave_forces.shape == (s.sheave_count,) and st.beam_angles.shape == (s.beam_count,)
    scale = np.abs(angles).max()
    assert scale > 1e-3  # the beams turn by mrad
    np.testing.assert_allclose(st.sheave_forces, forces, rtol=1e-5)
    np.testing.assert_allclose(st.beam_angles, angles, atol=1e-4 * scale, rtol=0)
    np.testing.assert_allclose(st.sheave_points, points, atol=1e-6)
    assert st.rocker_angle == st.beam_angles[0] and st.solver["static_residual"] < 1e-9


def _split(name: str, at: int) -> tuple:
    """A fixed-tower scenario, and the same sheaves as two fixed towers (the first ``at`` sheaves, the rest)."""
    one = load_scenario(name, ["galerkin.solver=LSODA", "galerkin.modes=32", "simulation.duration=0.2"])
    data = one.to_dict()
    sup = data["support"]
    data["support"] = [
        sup | {"sheave_x": sup["sheave_x"][:at], "sheave_top": sup["sheave_top"][:at]},
        sup | {"sheave_x": sup["sheave_x"][at:], "sheave_top": sup["sheave_top"][at:]},
    ]
    return one, from_dict(data, source="split")


def test_one_fixed_tower_split_in_two_gives_the_same_numbers():
    # The contact laws of both towers concatenated left to right are the one tower's: equal to rounding
    # (measured: statics equal, the 0.2 s LSODA run within 1e-13 of each signal's peak); tolerance 1e-9.
    one, two = _split("level2", 1)
    assert len(two.towers) == 2 and two.sheave_count == one.sheave_count
    a, b = simulate(one), simulate(two)
    np.testing.assert_allclose(b.static.sheave_forces, a.static.sheave_forces, rtol=1e-12)
    np.testing.assert_allclose(b.static.w, a.static.w, rtol=0, atol=1e-12)
    for name in ("sheave_forces", "rope_w_at_cabin", "probe_w", "cabin_y"):
        ref = getattr(a, name)
        np.testing.assert_allclose(getattr(b, name), ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def test_a_run_over_two_towers_starts_from_its_statics_and_keeps_every_roller():
    s = fixed_and_rocker(48.0, ["galerkin.modes=32", "simulation.duration=0.05", "cabin.load=oscillator"])
    r = simulate(s)
    assert r.sheave_forces.shape == (len(r.t), 4) and r.beam_angles.shape == (len(r.t), 1)
    np.testing.assert_allclose(r.sheave_forces[0], r.static.sheave_forces, rtol=1e-6)
    np.testing.assert_array_equal(r.rocker_angle, r.beam_angles[:, 0])
    columns = r.columns(with_rocker=s.beam_count >= 1)
    assert "rocker_angle" in columns and [c for c in columns if c.startswith("sheave")] == [
        f"sheave{i}_force" for i in range(1, 5)
    ]


@pytest.mark.parametrize("push", ["normal", "vertical"])
@pytest.mark.parametrize("case", [two_batteries, fixed_and_rocker])
def test_the_jacobian_of_several_towers_matches_differences(case, push):
    # Radau's analytic modal columns over two batteries, or a fixed tower and a rocker (each tower's rows
    # through its own rollers, with the normal push also through the rope's slopes at them): against
    # central differences of the right-hand side, within 1e-5 of the column's largest entry.
    s = case(48.0, ["galerkin.modes=16", "galerkin.solver=Radau", f"galerkin.roller_push={push}"])
    system = build(s)
    state = solve(system)
    y = np.concatenate([state.T, state.z, 1e-3 * np.ones(system.n + system.nz)])
    f, jac = system.rhs(True), system.jacobian(True)
    J = jac(0.1, y)
    for col in (0, 3, system.n + system.nz, system.n + system.nz + 5):
        step = 1e-7
        e = np.zeros_like(y)
        e[col] = step
        column = (f(0.1, y + e) - f(0.1, y - e)) / (2 * step)
        assert np.abs(J[:, col] - column).max() <= 1e-5 * max(np.abs(column).max(), 1.0)


def test_the_modal_integrator_refuses_several_towers():
    s = load_scenario("towers2", ["galerkin.solver=modal", "galerkin.roller_push=vertical", "simulation.duration=0.01"])
    with pytest.raises(ScenarioError, match="galerkin.solver: the modal integrator carries one tower") as info:
        simulate(s)
    assert "\n" not in str(info.value)
