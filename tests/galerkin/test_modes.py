"""Modal matrices: eigenfrequencies against the exact pinned string/beam."""

import numpy as np
from scipy.linalg import eigh

from galerkin.modes import basis
from validation import exact
from ropeway_spec.scenario import load_scenario


def test_frequencies_from_eigenvalues_of_mass_and_stiffness():
    # The sines are the exact modes of the pinned string with bending stiffness,
    # so the eigenvalues of M^-1 K are the exact frequencies to rounding (1e-12).
    sc = load_scenario("bare-string", ["rope.bending_stiffness=5000", "galerkin.modes=40"])
    m = basis(sc)
    eigenvalues = eigh(np.diag(m.stiffness), np.diag(m.mass), eigvals_only=True)
    f = np.sqrt(eigenvalues) / (2 * np.pi)
    ref = exact.string_frequencies(np.arange(1, 41), 100.0, 196200.0, 6.4, bending_stiffness=5000.0)
    assert np.allclose(f, ref, rtol=1e-12)
    # fundamental of the bare string c / (2 L) with c = sqrt(S / mu) = 175.1 m/s
    assert abs(f[0] - np.sqrt(196200 / 6.4) / 200) < 1e-3 * f[0]


def test_gravity_load_projects_the_uniform_weight():
    # integral of -mu g sin(n pi x / L) dx: -2 mu g L / (n pi) for odd n, 0 for even n.
    m = basis(load_scenario("bare-string", ["galerkin.modes=6"]))
    n = np.arange(1, 7)
    expected = np.where(n % 2 == 1, -2 * 6.4 * 9.81 * 100.0 / (n * np.pi), 0.0)
    assert np.allclose(m.gravity_load, expected, rtol=1e-13, atol=1e-12)
