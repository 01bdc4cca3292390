"""The rocker's small swing on the rope against the exact linearised string-rocker frequencies."""

import numpy as np
from free_vibration import rocker_swing

from galerkin.model import simulate, solve_static

#: The strong components (spectral height above a fifth of the largest): measured at most 1.8e-4 (64 modes,
#: 10 s of which 7.3 s free). The rocker's geometric stiffness terms (the loads above the pivot) move the
#: roots by up to 4e-4; the fit lies between the roots with and without them, so this test does not
#: resolve those terms, only the coupled string-rocker dynamics.
TOLERANCE = 5e-4


def test_the_free_swing_has_the_exact_linearised_frequencies():
    # The six strongest components of the rocker angle after a light weight has crossed (the rocker
    # coupled with the rope's modes, 1.6-5.5 Hz) against the roots of the string-rocker determinant
    # (validation.exact.rocker_swing_matrix).
    fitted, heights, roots = rocker_swing(simulate, solve_static, ["galerkin.modes=64"])
    nearest = roots[np.argmin(np.abs(roots[None, :] - fitted[:, None]), axis=1)]
    error = fitted / nearest - 1
    print("fitted", fitted, "heights", heights, "exact", nearest, "relative", error)
    assert len(set(nearest)) == len(fitted)  # each component is its own root
    strong = heights > 0.2
    assert strong.sum() >= 4 and np.all(np.abs(error[strong]) < TOLERANCE)
    assert np.all(np.abs(error) < 3e-3)  # the weak 3.9 Hz one (6 % of the largest) fits less well over 7.3 s
