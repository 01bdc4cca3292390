"""Several cabins on one rope in the Galerkin model: the exact string polygon under several point loads, the
superposition of moving forces on the (linear) bare string, one [[cabin]] as the one [cabin], the columns."""

import numpy as np
import pytest
from cabins_cases import CABINS, bare_cabins

from galerkin.model import simulate, solve_static
from galerkin.static import solve
from galerkin.system import build
from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import from_dict, load_scenario
from validation import exact

#: EI = 0 and the residual flexibility: the string's statics up to the self-weight's series tail.
EXACT = ["rope.bending_stiffness=0", "galerkin.modes=128"]


@pytest.mark.parametrize("second", ["force", "mass", "oscillator"])
def test_two_cabins_at_rest_on_the_exact_string_polygon(second):
    s = bare_cabins([CABINS[0], (second, *CABINS[1][1:])], EXACT)
    st = solve_static(s)
    g, rope = s.simulation.gravity, s.rope
    loads = [(c.position, c.mass * g) for c in s.cabins]
    w, _ = exact.string_static(st.x, rope.span, rope.tension, rope.mass_per_length, g, loads=loads)
    error = np.abs(st.w - w).max() / np.abs(w).max()
    print(f"{second}: {error:.2e}")
    assert error < 1e-5
    np.testing.assert_allclose(st.cabins_x, [60.0, 30.0])
    np.testing.assert_allclose(st.cabins_force, [400.0 * g, 300.0 * g], rtol=1e-12)
    assert st.cabin_x == 60.0 and st.cabin_force == st.cabins_force[0]


#: The linear bare string: 8 modes, DOP853 at rtol 1e-9 (the four runs: 7 s on the loaded machine).
LINEAR = [
    "galerkin.modes=8",
    "galerkin.solver=DOP853",
    "galerkin.rtol=1e-9",
    "galerkin.atol=1e-15",
    "simulation.duration=2.5",
    "output.map_points=101",
]


def test_two_moving_forces_are_the_sum_of_each_alone():
    # The bare string is linear: with both forces the deflection less the self-weight run's is the sum of
    # each force's alone, cabin 1 leaving at 2 s within the run. Measured: 3.8e-11 of the peak on the map
    # and the probes (rtol 1e-12 and 16 modes: 2.5e-14); tolerance 1e-9.
    both, one, two, none = (simulate(bare_cabins(c, LINEAR)) for c in (CABINS, CABINS[:1], CABINS[1:], ()))
    for name in ("map_w", "probe_w"):
        a = getattr(both, name) - getattr(none, name)
        b = getattr(one, name) + getattr(two, name) - 2 * getattr(none, name)
        assert np.abs(a - b).max() <= 1e-9 * np.abs(a).max(), name
    assert both.cabin_count == 2 and both.cabins.shape == (len(both.t), 2, 4)
    for k, single in enumerate((one, two)):  # each cabin's own track: x, and its weight while on the rope
        track = both.cabin_track(k)
        np.testing.assert_array_equal(track["cabin_x"], single.cabin_x)
        np.testing.assert_array_equal(track["cabin_force"], single.cabin_force)
    gone = both.t >= 2.0
    assert np.all(both.cabin_track(0)["cabin_x"][gone] == 100.0) and np.all(
        both.cabin_track(0)["cabin_force"][gone] == 0
    )


def test_one_cabin_array_is_the_one_cabin():
    s = load_scenario("level1", ["galerkin.modes=16", "simulation.duration=0.05"])
    data = s.to_dict()
    data["cabin"] = [data["cabin"]]
    one = from_dict(data, source="one [[cabin]]")
    assert one == s and one.hash() == s.hash() and one.to_dict() == s.to_dict()
    a, b = simulate(s), simulate(one)
    np.testing.assert_array_equal(a.map_w, b.map_w)
    np.testing.assert_array_equal(a.cabin_force, b.cabin_force)


def test_columns_name_every_cabin():
    s = bare_cabins([("oscillator", 400.0, 60.0, 20.0), ("mass", 300.0, 30.0, 20.0), ("force", 200.0, 10.0, 20.0)])
    r = simulate(s.with_values(**{"galerkin.modes": 8, "galerkin.solver": "LSODA", "simulation.duration": 0.02}))
    columns = list(r.columns(with_rocker=False, with_cabin_force=[True, True, False]))
    assert columns[:12] == [
        "t",
        *("cabin1_x", "cabin1_y", "rope_w_at_cabin1", "cabin1_force"),
        *("cabin2_x", "cabin2_y", "rope_w_at_cabin2", "cabin2_force"),
        *("cabin3_x", "cabin3_y", "rope_w_at_cabin3"),
    ]
    np.testing.assert_allclose(r.cabin_track(2)["cabin_force"], 200.0 * s.simulation.gravity)
    # the oscillator hangs m g / k below the rope point under it, the tail mass sits on it
    np.testing.assert_allclose(r.static.extra["cabin1_y_m"] - r.cabin_track(0)["rope_w_at_cabin"][0], -400 * 9.81 / 1e6)


def test_the_jacobian_of_several_sprung_cabins_matches_differences():
    # Radau's analytic modal columns with two sprung cabins (an oscillator and a tail mass, each its own row):
    # against central differences of the right-hand side, within 1e-5 of the column's largest entry.
    s = bare_cabins([("oscillator", 400.0, 60.0, 20.0), ("mass", 300.0, 30.0, 20.0)], ["galerkin.modes=12"])
    system = build(s)
    state = solve(system)
    y = np.concatenate([state.T, state.z, 1e-3 * np.ones(system.n + system.nz)])
    f, jac = system.rhs(True), system.jacobian(True)
    J = jac(0.1, y)
    for col in (0, 5, system.n + system.nz, system.n + system.nz + 3):
        step = 1e-7
        e = np.zeros_like(y)
        e[col] = step
        column = (f(0.1, y + e) - f(0.1, y - e)) / (2 * step)
        assert np.abs(J[:, col] - column).max() <= 1e-5 * max(np.abs(column).max(), 1.0)


def test_the_modal_integrator_refuses_several_cabins():
    s = bare_cabins(CABINS, ["galerkin.solver=modal", "simulation.duration=0.01"])
    with pytest.raises(ScenarioError, match="galerkin.solver: the modal integrator carries one cabin") as info:
        simulate(s)
    assert "\n" not in str(info.value)
