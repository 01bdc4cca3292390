"""scipy's BDF with its Newton matrix factored by blocks, for y = (q, v) with q' = v.

BDF factors I - c J (c = h / alpha, s) whenever its step or order changes: on
the line (256 modes, 36 support coordinates: 584 states) that dense LU was
half of a run. The system's Jacobian (RopeSystem.jacobian) has the kinematic
rows [0, I] exactly, so I - c J = [[I, -c I], [A21, A22]] and

    x1 - c x2 = b1,  A21 x1 + A22 x2 = b2  =>  (A22 + c A21) x2 = b2 - A21 b1,  x1 = b1 + c x2:

one LU of half the size (an eighth of the work), the same solution to
rounding. A matrix without that structure takes scipy's dense LU.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.integrate import BDF
from scipy.linalg import lu_factor, lu_solve


def kinematic_blocks(A: np.ndarray) -> tuple[int, float] | None:
    """(m, c) when A = [[I, -c I], [., .]] exactly with m = half its size, else None."""
    size = A.shape[0]
    if size % 2 or A.ndim != 2 or A.shape[1] != size:
        return None
    m = size // 2
    c = -float(A[0, m])
    eye = np.eye(m)
    if np.array_equal(A[:m, :m], eye) and np.array_equal(A[:m, m:], -c * eye):
        return m, c
    return None


def block_factor(A: np.ndarray) -> tuple[Any, ...] | None:
    """The factors of A by blocks ((m, c, A21, LU of A22 + c A21)), None without the structure."""
    blocks = kinematic_blocks(A)
    if blocks is None:
        return None
    m, c = blocks
    lower = A[m:, :m].copy()
    return m, c, lower, lu_factor(A[m:, m:] + c * lower, overwrite_a=True)


def block_solve(factors: tuple[Any, ...], b: np.ndarray) -> np.ndarray:
    """x of A x = b from :func:`block_factor`'s factors."""
    m, c, lower, lu = factors
    x2 = lu_solve(lu, b[m:] - lower @ b[:m])
    return np.concatenate([b[:m] + c * x2, x2])


class SecondOrderBDF(BDF):
    """BDF (scipy.integrate.BDF, same options) with :func:`block_factor` for its Newton matrices."""

    def __init__(self, fun, t0, y0, t_bound, **options):
        super().__init__(fun, t0, y0, t_bound, **options)
        dense_lu, dense_solve = self.lu, self.solve_lu

        def lu(A):
            factors = block_factor(A)
            if factors is None:
                return False, dense_lu(A)  # counts itself in nlu
            self.nlu += 1
            return True, factors

        def solve_lu(LU, b):
            by_blocks, factors = LU
            return block_solve(factors, b) if by_blocks else dense_solve(factors, b)

        self.lu, self.solve_lu = lu, solve_lu
