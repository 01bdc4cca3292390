"""The tail mass reaching the anchor: explicit methods stop there, with a hint; LSODA carries it."""

import pytest

from galerkin.model import simulate
from ropeway_spec.errors import SolverError
from ropeway_spec.scenario import load_scenario

ARRIVAL = ["cabin.load=mass", "cabin.position=94", "simulation.duration=0.3", "galerkin.modes=64"]


def test_an_explicit_method_names_the_stiff_end_and_the_cure():
    # The law R F = y_c - w_N stiffens without bound as R -> 0 at the anchor (x = 100 m at 0.3 s).
    with pytest.raises(SolverError, match=r"DOP853.*stiffens as it reaches the anchor.*LSODA"):
        simulate(load_scenario("battery4", [*ARRIVAL, "galerkin.solver=DOP853"]))


def test_lsoda_carries_the_tail_mass_onto_the_anchor():
    result = simulate(load_scenario("battery4", [*ARRIVAL, "galerkin.solver=LSODA"]))
    assert result.t[-1] == pytest.approx(0.3) and result.cabin_x[-1] == pytest.approx(100.0)
