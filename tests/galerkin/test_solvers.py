"""solve_ivp methods against each other and against a tight reference."""

import numpy as np
import pytest

from galerkin.model import simulate
from ropeway_spec.scenario import load_scenario

#: Level 2 (sprung sheaves, oscillator cabin) for 1 s from 40 m: the cabin
#: crosses both sheaves and the first one lifts off.
BASE = ["galerkin.modes=16", "simulation.duration=1.0", "cabin.position=40"]


def signals(r):
    return np.column_stack([r.cabin_y, r.rope_w_at_cabin, r.sheave_forces, r.probe_w, r.cabin_force])


def run(solver, rtol):
    return simulate(
        load_scenario(
            "level2", BASE + [f"galerkin.solver={solver}", f"galerkin.rtol={rtol}", f"galerkin.atol={rtol * 1e-3}"]
        )
    )


@pytest.fixture(scope="module")
def reference():
    return signals(run("DOP853", 1e-12))


def error(r, ref):
    """Largest error of any signal relative to that signal's peak."""
    return float(np.max(np.abs(signals(r) - ref).max(axis=0) / np.abs(ref).max(axis=0)))


@pytest.mark.parametrize("method", ["RK45", "DOP853", "Radau", "BDF", "LSODA"])
def test_methods_converge_to_the_reference_as_tolerances_tighten(method, reference):
    # Each method controls its local error to rtol; over the ~1000 steps of the
    # run the global error grows to at most a few hundred rtol (measured: 3x for
    # DOP853 up to 180x for BDF). Accept 300 rtol, and a tenfold gain from
    # rtol 1e-5 to 1e-7.
    coarse, fine = error(run(method, 1e-5), reference), error(run(method, 1e-7), reference)
    print(f"{method}: error {coarse:.2e} at rtol 1e-5, {fine:.2e} at rtol 1e-7")
    assert coarse < 300 * 1e-5 and fine < 300 * 1e-7
    assert fine < coarse / 10


def test_explicit_and_implicit_agree_within_their_tolerances():
    # RK45 (explicit) and Radau, BDF (implicit) at rtol 1e-7: pairwise within the
    # sum of their 300-rtol global error bounds above.
    explicit = signals(run("RK45", 1e-7))
    for method in ("Radau", "BDF"):
        implicit = signals(run(method, 1e-7))
        diff = np.max(np.abs(explicit - implicit).max(axis=0) / np.abs(explicit).max(axis=0))
        assert diff < 600 * 1e-7, method


def test_solver_statistics_are_reported():
    r = run("Radau", 1e-5)
    assert r.solver["solver"] == "Radau" and r.solver["nfev"] > 0 and r.solver["njev"] > 0
    assert r.solver["static_residual"] < 1e-9
