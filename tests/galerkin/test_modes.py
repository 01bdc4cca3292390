"""Modal matrices: eigenfrequencies against the exact pinned string/beam."""

import numpy as np

from galerkin.modes import basis
from ropeway_spec.scenario import load_scenario
from validation import exact


def test_frequencies_of_a_free_vibration_are_the_exact_beam_string_ones():
    # A weight leaves the bare string (EI = 5000 N m^2, so bending shifts f_5 by 3e-4) at the right anchor;
    # the free vibration after it at 37 m is fitted with 12 sinusoids (validation.metrics.fit_frequencies,
    # as section 4) and the first 5 frequencies (those section 4 checks) must be k_n sqrt((S + EI k_n^2) / mu) / (2 pi) within
    # 2e-5 (a tenth of the EI shift of f_5; below FREQUENCY_REL = 0.5 %).
    from galerkin.model import simulate
    from validation.metrics import fit_frequencies
    from validation.sections.exact import RELEASE

    sc = load_scenario("bare-string", ["rope.bending_stiffness=5000", "galerkin.modes=64"]).with_values(**RELEASE)
    r = simulate(sc)
    free = r.t >= (sc.rope.span - sc.cabin.position) / sc.cabin.speed + 0.1
    ref = exact.string_frequencies(np.arange(1, 13), 100.0, 196200.0, 6.4, bending_stiffness=5000.0)
    fitted = fit_frequencies(r.t[free], r.probe_w[free, 0], ref * 1.01)
    error = np.abs(fitted[:5] / ref[:5] - 1)
    print(f"relative frequency errors {error}")
    assert np.all(error < 2e-5)
    string = exact.string_frequencies(np.arange(1, 9), 100.0, 196200.0, 6.4)
    assert abs(fitted[4] / string[4] - 1) > 2e-4  # the bending shift is seen, not only the string's n c / 2L


def test_gravity_load_projects_the_uniform_weight():
    # integral of -mu g sin(n pi x / L) dx: -2 mu g L / (n pi) for odd n, 0 for even n.
    m = basis(load_scenario("bare-string", ["galerkin.modes=6"]))
    n = np.arange(1, 7)
    expected = np.where(n % 2 == 1, -2 * 6.4 * 9.81 * 100.0 / (n * np.pi), 0.0)
    assert np.allclose(m.gravity_load, expected, rtol=1e-13, atol=1e-12)


def test_the_shape_recurrence_gives_the_sines():
    # Many points at once take the rotation recurrence (re-anchored every 32 modes). Arguments up to
    # k x = 3200 rad carry ~3e-13 of rounding in sin itself; the recurrence stays within 2e-12 (9e-13 measured).
    from galerkin.modes import sine_rows

    k = np.arange(1, 1025) * np.pi / 100.0
    x = np.linspace(0.0, 100.0, 777).reshape(7, 111)
    assert np.max(np.abs(sine_rows(k, x) - np.sin(np.multiply.outer(x, k)))) < 2e-12
