"""BDF with its Newton matrix factored by the blocks of y = (q, v) (galerkin.block_bdf)."""

import numpy as np
import pytest

import galerkin.block_bdf as block_bdf
import galerkin.integrators as integrators
from galerkin.block_bdf import block_factor, block_solve, kinematic_blocks
from galerkin.model import simulate
from ropeway_spec.scenario import load_scenario


def _newton_matrix(m: int, c: float, seed: int = 0) -> np.ndarray:
    """I - c J for J = [[0, I], [A, B]] with random A, B (BDF's matrix for y = (q, v))."""
    rng = np.random.default_rng(seed)
    J = np.zeros((2 * m, 2 * m))
    J[:m, m:] = np.eye(m)
    J[m:, :m] = -np.diag(rng.uniform(1.0, 1e4, m)) + rng.normal(size=(m, m))
    J[m:, m:] = -np.diag(rng.uniform(0.0, 10.0, m)) + 0.1 * rng.normal(size=(m, m))
    return np.eye(2 * m) - c * J


@pytest.mark.parametrize("m, c", [(1, 0.3), (7, 1e-3), (60, 2e-2)])
def test_the_block_solution_is_the_dense_one(m, c):
    A = _newton_matrix(m, c)
    assert kinematic_blocks(A) == (m, pytest.approx(c, rel=1e-15))
    b = np.random.default_rng(1).normal(size=2 * m)
    x = block_solve(block_factor(A.copy()), b)
    # one solve of a well-conditioned system: the residual at rounding level
    assert np.max(np.abs(A @ x - b)) < 1e-11 * np.max(np.abs(b)) * np.linalg.cond(A)
    assert np.allclose(x, np.linalg.solve(A, b), rtol=1e-10, atol=1e-12)


def test_a_matrix_without_the_kinematic_rows_is_left_to_the_dense_lu():
    A = _newton_matrix(5, 1e-2)
    A[0, 3] += 1e-12  # the first rows no longer [I, -c I] exactly
    assert kinematic_blocks(A) is None and block_factor(A) is None
    assert kinematic_blocks(np.eye(3)) is None  # odd size


def test_bdf_by_blocks_takes_scipys_steps(monkeypatch):
    # The same method, only the linear algebra of its Newton matrix differs: the same
    # steps, factorisations and evaluations, and the time series to rounding
    # (measured 6e-13 of the peak sheave force on 1 s of battery4).
    scenario = load_scenario("battery4", ["galerkin.solver=BDF", "simulation.duration=0.3", "galerkin.modes=48"])
    factored = []

    def counting(A):
        factors = block_factor(A)
        factored.append(factors is not None)
        return factors

    monkeypatch.setattr(block_bdf, "block_factor", counting)
    fast = simulate(scenario)
    assert factored and all(factored)  # every Newton matrix went by blocks
    monkeypatch.setattr(integrators, "METHODS", {})
    ref = simulate(scenario)
    for key in ("nfev", "njev", "nlu"):
        assert fast.solver[key] == ref.solver[key], key
    for name in ("sheave_forces", "beam_angles", "rope_w_at_cabin"):
        a, b = getattr(fast, name), getattr(ref, name)
        assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b)), name
