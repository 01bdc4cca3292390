"""The multibody rocker's small swing on the rope against the exact linearised string-rocker frequencies."""

import numpy as np
import pytest
from free_vibration import rocker_swing

from mbs_ropeway.model import simulate, solve_static

#: Measured at most 4.5e-4 over the six components (200 elements, 1 ms, 12 s). The ANCF rope has EI and
#: wraps the sheave circles where the exact string has point contacts; 1e-3 holds both within a tenth of
#: the report's frequency budget (0.5 %).
TOLERANCE = 1e-3


@pytest.mark.slow
def test_the_free_swing_has_the_exact_linearised_frequencies():
    fitted, heights, roots = rocker_swing(simulate, solve_static)
    nearest = roots[np.argmin(np.abs(roots[None, :] - fitted[:, None]), axis=1)]
    error = fitted / nearest - 1
    print("fitted", fitted, "heights", heights, "exact", nearest, "relative", error)
    assert len(set(nearest)) == len(fitted)
    strong = heights > 0.2
    assert strong.sum() >= 4 and np.all(np.abs(error[strong]) < TOLERANCE)
    assert np.all(np.abs(error) < 3e-3)
