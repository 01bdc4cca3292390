"""The stepped horizontal tension (galerkin.horizontal_tension = "stepped"): the basis about xi, its
statics against the exact stepped polygon, the settings it refuses."""

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import brentq

from galerkin.model import solve_static
from galerkin.modes import TensionSteps, basis
from galerkin.settings import run_check
from ropeway_spec.scenario import load_scenario
from validation import exact, metrics

STEPPED = ["galerkin.horizontal_tension=stepped"]


def _string(modes: int):
    return load_scenario("bare-string", [f"galerkin.modes={modes}", "rope.bending_stiffness=0"])


def test_a_basis_stepped_nowhere_is_the_constant_tensions():
    s = _string(24)
    flat = basis(s, TensionSteps(np.array([31.0, 64.0]), np.full(3, s.rope.tension)))
    plain = basis(s)
    np.testing.assert_allclose(flat.mass_matrix, np.diag(plain.mass), rtol=0, atol=1e-12 * plain.mass[0])
    np.testing.assert_allclose(flat.stiffness, plain.stiffness, rtol=1e-13)
    np.testing.assert_allclose(
        flat.gravity_load, plain.gravity_load, rtol=0, atol=1e-12 * np.abs(plain.gravity_load).max()
    )
    assert flat.xi_span == pytest.approx(s.rope.span, rel=1e-15)


def test_the_mass_matrix_is_the_integral_of_the_mass_per_xi_over_the_sine_products():
    # an independent quadrature (Gauss-Legendre on each piece) of mu H / S sin(k_n xi) sin(k_m xi)
    s = _string(16)
    steps = TensionSteps(np.array([22.0, 58.0]), np.array([0.96, 0.98, 1.0]) * s.rope.tension)
    b = basis(s, steps)
    nodes, weights = np.polynomial.legendre.leggauss(40)
    knots_x, knots_xi = b.xi_knots
    total = np.zeros_like(b.mass_matrix)
    for i, value in enumerate(steps.values):
        lo, hi = knots_xi[i], knots_xi[i + 1]
        xi = 0.5 * (hi - lo) * nodes + 0.5 * (hi + lo)
        rows = np.sin(np.outer(xi, b.k))
        total += s.rope.mass_per_length * value / s.rope.tension * 0.5 * (hi - lo) * (rows.T * weights) @ rows
    np.testing.assert_allclose(b.mass_matrix, total, rtol=0, atol=1e-11 * b.mass[0])
    assert np.allclose(b.xi(knots_x), knots_xi) and b.xi_span > s.rope.span


@pytest.mark.parametrize("modes", [64, 128])
def test_the_stepped_basis_gives_the_two_tension_strings_exact_frequencies(modes):
    # A pinned string of tension 0.95 S over 0.37 L and S beyond (mu the same): the exact frequencies are the
    # roots of H1 k1 cos(k1 a) sin(k2 b) + H2 k2 cos(k2 b) sin(k1 a) = 0, k_i = omega sqrt(mu / H_i). Measured:
    # the six lowest within 6.4e-9 (64 modes) and 7.7e-10 (128); the constant tension's lie 1-2.5 % off.
    s = _string(modes)
    span, tension, mu = s.rope.span, s.rope.tension, s.rope.mass_per_length
    a, h1, h2 = 0.37 * span, 0.95 * tension, tension
    b = basis(s, TensionSteps(np.array([a]), np.array([h1, h2])))
    omega = np.sqrt(scipy.linalg.eigh(np.diag(b.stiffness), b.mass_matrix, eigvals_only=True)[:6])

    def characteristic(w):
        k1, k2 = w * np.sqrt(mu / h1), w * np.sqrt(mu / h2)
        return h1 * k1 * np.cos(k1 * a) * np.sin(k2 * (span - a)) + h2 * k2 * np.cos(k2 * (span - a)) * np.sin(k1 * a)

    grid = np.linspace(0.01, 1.2 * omega[-1], 20000)
    values = characteristic(grid)
    roots = [brentq(characteristic, grid[i], grid[i + 1]) for i in np.flatnonzero(values[:-1] * values[1:] < 0)][:6]
    np.testing.assert_allclose(omega, roots, rtol=2e-8)
    constant = np.sqrt(basis(s).stiffness / basis(s).mass)[:6]
    assert np.abs(constant / roots - 1).max() > 0.01


def test_galerkin_line_statics_are_the_exact_polygon_with_the_tension_stepped_at_every_roller():
    # validation.exact.tower_contacts with the tension stepped by F t at every roller (the cabins hang
    # vertically, as this model takes them), H = S in the counterweight's span. Measured: each roller's force
    # within 2.2e-5, the beam angles within 9.7e-6 of the largest, each piece's H within 0.6 N (3e-6 of S);
    # 7 solves of the fixed point. The left anchor's H is 3.5 % below S.
    line = load_scenario("line", STEPPED)
    angles, forces, _, tension = metrics.exact_towers_tension(line, exact.Stepping(loads=False))
    result = solve_static(line)
    np.testing.assert_allclose(result.sheave_forces, forces, rtol=5e-5)
    np.testing.assert_allclose(result.beam_angles, angles, rtol=0, atol=3e-5 * np.max(np.abs(angles)))
    values = np.array(result.solver["horizontal_tension_N"])
    np.testing.assert_allclose(values, tension.values, rtol=0, atol=1e-5 * line.rope.tension)
    assert values[-1] == line.rope.tension and values[0] < 0.97 * line.rope.tension
    constant = solve_static(load_scenario("line", ["galerkin.horizontal_tension=constant"]))
    assert np.abs(constant.sheave_forces / forces - 1).max() > 0.01  # the constant tension's are 1.1-3.8 % off


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["galerkin.solver=modal", "galerkin.roller_push=vertical"], "galerkin.horizontal_tension: the modal"),
        (["galerkin.roller_push=vertical"], 'set galerkin.roller_push = "normal"'),
    ],
)
def test_the_stepped_tension_refuses_what_it_does_not_carry(overrides, message):
    s = load_scenario("line", [*STEPPED, *overrides])
    problems = run_check(s.galerkin, s)
    assert len(problems) == 1 and message in problems[0]
    assert problems[0].startswith("galerkin.")


def test_an_unknown_tension_law_is_refused_by_name():
    with pytest.raises(Exception, match="galerkin.horizontal_tension"):
        load_scenario("line", ["galerkin.horizontal_tension=linear"])
