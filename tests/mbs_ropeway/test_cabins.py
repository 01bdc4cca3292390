"""Several cabins on one rope in the multibody model: the exact string polygon under several point loads, two
moving forces against each alone (the elastic rope is nonlinear: to the moving-force tolerance), each carriage
leaving at its own time."""

import numpy as np
import pytest
from cabins_cases import CABINS, bare_cabins

from mbs_ropeway.model import simulate, solve_static
from validation import exact, tolerances

#: The first cabin leaves at 0.6 s of the 0.8 s run; 50 elements (a run: under 1 s).
MOVING = (("force", 400.0, 88.0, 20.0), ("force", 300.0, 50.0, 20.0))
SHORT = ["mbs.elements=50", "simulation.duration=0.8", "output.map_points=101"]


@pytest.mark.parametrize("second", ["force", "mass", "oscillator"])
def test_two_cabins_at_rest_on_the_exact_string_polygon(second):
    # The default rope (200 elements, EI = 100 N m^2): w within 1.5e-3 of its peak of the exact string with
    # both point loads (measured 9.4e-4 for each load model; the error is first order in the element length, 0.35 % at 100
    # elements on level 1); each carriage's joint force is its weight within 1e-6.
    s = bare_cabins([CABINS[0], (second, *CABINS[1][1:])])
    st = solve_static(s)
    g, rope = s.simulation.gravity, s.rope
    w, _ = exact.string_static(
        st.x, rope.span, rope.tension, rope.mass_per_length, g, loads=[(c.position, c.mass * g) for c in s.cabins]
    )
    error = np.abs(st.w - w).max() / np.abs(w).max()
    print(f"{second}: {error:.2e}")
    assert error < 1.5e-3
    np.testing.assert_allclose(st.cabins_force, [400.0 * g, 300.0 * g], rtol=1e-6)
    assert st.extra["cabin2_rope_force_N"] == st.cabins_force[1] and st.cabin_force == st.cabins_force[0]


def test_two_moving_forces_against_each_alone():
    # With both forces the deflection less the self-weight run's is the sum of each alone within
    # tolerances.MOVING_FORCE_REL = 0.5 % of its peak (the elastic rope's geometric nonlinearity and the
    # integrator; measured 0.092 % on the map, 0.087 % at the probes); cabin 1 leaves at 0.6 s, its own
    # segment boundary (its last step before the counterweight end, a few mm short of L), and after it the contract's values (x = L, no force).
    both, one, two, none = (simulate(bare_cabins(c, SHORT)) for c in (MOVING, MOVING[:1], MOVING[1:], ()))
    for name in ("map_w", "probe_w"):
        a = getattr(both, name) - getattr(none, name)
        b = getattr(one, name) + getattr(two, name) - 2 * getattr(none, name)
        error = np.abs(a - b).max() / np.abs(a).max()
        print(f"{name}: {error:.2e}")
        assert error <= tolerances.MOVING_FORCE_REL, name
    leave = both.solver["segments"][0]["t_end"]  # the last step on the rope: the counterweight end is mm short of L
    assert len(both.solver["segments"]) == 2 and 0.59 < leave < 0.6
    first, second = both.cabin_track(0), both.cabin_track(1)
    gone = both.t > leave + 1e-9
    assert np.all(first["cabin_x"][gone] == 100.0) and np.all(first["cabin_force"][gone] == 0.0)
    np.testing.assert_allclose(first["cabin_x"][~gone], 88.0 + 20.0 * both.t[~gone], atol=1e-6)
    np.testing.assert_allclose(second["cabin_x"], 50.0 + 20.0 * both.t, atol=1e-6)
    assert np.all(np.abs(second["cabin_force"][:-1] - 300.0 * 9.81) < 1e-3 * 300.0 * 9.81)
