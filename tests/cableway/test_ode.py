"""The cable-way cabin's hand-derived equations of motion (cableway.ode)."""

import math

import numpy as np
import pytest

from cableway import ode
from cableway.params import ODE_SOLVERS, load_cableway

#: Integrator settings far below every tolerance used here.
STRICT = {"ode_solver": "DOP853", "rtol": 1e-10, "atol": 1e-12}
#: Displaced, undriven, undamped: the energy case.
FREE = {"w0": 0.0, "d": 0.0, "Dbeta": 0.0, "s_offset": 0.05, "u_offset": 0.02, "beta_offset": 20.0}


def _positions(cw, q):
    """Centres of mass of trolley, bearing and cabin from the issue's definitions (not the model's)."""
    a = math.radians(cw.alpha)
    e_t, e_n = np.array([math.cos(a), math.sin(a)]), np.array([math.sin(a), -math.cos(a)])
    s, u, beta = q
    trolley = s * e_t
    bearing = trolley + (cw.r + u) * e_n
    cabin = bearing + cw.l * np.array([-math.sin(beta), -math.cos(beta)])  # beta > 0: downhill, clockwise
    return trolley, bearing, cabin


def test_mass_matrix_is_the_kinetic_energy_of_the_three_bodies():
    # T = sum m_i |v_i|^2 / 2 + I3 beta-dot^2 / 2 with v_i by central differences of
    # the positions: agreement to the O(h^2) difference error (h = 1e-6, ~1e-9 J of ~500 J).
    cw = load_cableway(None, ["cableway.alpha=27"])
    p = ode.parameters(cw)
    q, qd, h = np.array([0.1, 0.03, 0.4]), np.array([1.3, -0.7, 2.1]), 1e-6
    ahead, behind = _positions(cw, q + h * qd), _positions(cw, q - h * qd)
    masses = (cw.m1, cw.m2, cw.m3)
    kinetic = sum(0.5 * m * np.sum(((a - b) / (2 * h)) ** 2) for m, a, b in zip(masses, ahead, behind))
    kinetic += 0.5 * cw.I3 * qd[2] ** 2
    M = ode.mass_matrix(p, q[2])
    assert np.allclose(M, M.T) and np.all(np.linalg.eigvalsh(M) > 0)
    assert 0.5 * qd @ M @ qd == pytest.approx(kinetic, rel=1e-9)


def _potential(cw, q):
    """Potential energy from the issue's definitions, derived here apart from the model: gravity on the
    three centres of mass (_positions, y up) and the two springs, the towing spring cs on s (drum at rest)
    and the bearing spring cf on u."""
    s, u, _ = q
    heights = [position[1] for position in _positions(cw, q)]
    return cw.g * sum(m * y for m, y in zip((cw.m1, cw.m2, cw.m3), heights)) + 0.5 * cw.cs * s**2 + 0.5 * cw.cf * u**2


def test_gravity_and_springs_are_the_gradient_of_the_potential():
    # With q-dot = 0 and the drum at rest, Q = -dV/dq with V derived in this file (not the model's energy());
    # central differences (h = 1e-6, error ~1e-6 N) of forces ~3e3 N.
    cw = load_cableway(None, ["cableway.w0=0"])
    p, q, h = ode.parameters(cw), np.array([0.1, 0.03, 0.4]), 1e-6
    forces = ode.generalized_forces(p, 1.0, np.concatenate([q, np.zeros(3)]))
    assert np.max(np.abs(forces)) > 1e3
    for k in range(3):
        dq = np.zeros(3)
        dq[k] = h
        gradient = (_potential(cw, q + dq) - _potential(cw, q - dq)) / (2 * h)
        assert forces[k] == pytest.approx(-gradient, abs=1e-5)
    # and the model's energy() holds the same potential (up to a constant) at rest
    states = [np.concatenate([q + dq, np.zeros(3)]) for dq in (np.zeros(3), np.array([0.2, -0.01, 0.3]))]
    model = [ode.energy(cw, y)[0] for y in states]
    mine = [_potential(cw, y[:3]) for y in states]
    assert model[1] - model[0] == pytest.approx(mine[1] - mine[0], rel=1e-12)


def test_static_start_is_an_equilibrium_held_with_the_drum_off():
    # Drum off: the start must not move. The accelerations there are round-off
    # (< 1e-12 m/s^2); integrated at atol 1e-12 nothing moves by more than 1e-10.
    cw = load_cableway(None, ["cableway.w0=0"]).replace(**STRICT)
    y0 = ode.initial_state(cw)
    assert np.max(np.abs(ode.rhs(0.0, y0, ode.parameters(cw)))) < 1e-12
    result = ode.simulate(cw)
    assert np.max(np.abs(result.s - y0[0])) < 1e-10
    assert np.max(np.abs(result.u - y0[1])) < 1e-10
    assert np.max(np.abs(result.beta_deg)) < 1e-8


def test_the_seeds_start_value_leaves_the_bearing_weight_unbalanced():
    # The seed starts from u0 = m3 g cos(a) / cf; the normal balance then misses
    # exactly the bearing's weight component m2 g cos(a) (exact up to round-off).
    cw = load_cableway()
    a = math.radians(cw.alpha)
    y = ode.equilibrium(cw)
    assert y[1] == pytest.approx((cw.m2 + cw.m3) * cw.g * math.cos(a) / cw.cf, rel=1e-15)
    y[1] = cw.m3 * cw.g * math.cos(a) / cw.cf
    q_u = ode.generalized_forces(ode.parameters(cw), 0.0, y)[1]
    assert q_u == pytest.approx(cw.m2 * cw.g * math.cos(a), rel=1e-9)


def test_energy_is_conserved_to_the_integrator_tolerance():
    # Dampers and drum off, system displaced: the energy change is the
    # integrator's error, so it shrinks with the tolerance (measured for DOP853:
    # 6.8e-8 J at rtol 1e-10 and 1.0e-3 J at rtol 1e-6 of the 433 J put in).
    cw = load_cableway().replace(**FREE)
    put_in = ode.energy(cw, ode.initial_state(cw))[0] - ode.energy(cw, ode.equilibrium(cw))[0]
    assert put_in > 100.0
    drift = {}
    for rtol, atol in ((1e-6, 1e-8), (1e-10, 1e-12)):
        _, y, _ = ode.integrate(cw.replace(ode_solver="DOP853", rtol=rtol, atol=atol))
        energy = ode.energy(cw, y)
        drift[rtol] = np.max(np.abs(energy - energy[0])) / put_in
    assert drift[1e-10] < 1e-9  # 1.6e-10 measured
    assert drift[1e-6] < 2e-5  # 2.4e-6 measured
    assert drift[1e-10] < drift[1e-6]


def test_output_grid_and_excursion_definition():
    cw = load_cableway(None, ["cableway.duration=1.0"])
    result = ode.simulate(cw)
    assert result.model == "ode" and result.t.size == 101
    assert np.array_equal(result.t, np.arange(101) * 0.01)
    assert np.allclose(result.excursion, result.s - (math.radians(cw.w0) * cw.R * result.t + cw.s0), atol=0)
    assert result.excursion[0] == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("solver", ODE_SOLVERS)
def test_every_solver_by_name_gives_the_same_motion(solver):
    # 1 s of the default run at rtol 1e-8 against DOP853 at 1e-12: the
    # differences are the solvers' errors, far below 1e-5 m and 1e-3 deg.
    cw = load_cableway(None, ["cableway.duration=1.0"])
    reference = ode.simulate(cw.replace(ode_solver="DOP853", rtol=1e-12, atol=1e-14))
    result = ode.simulate(cw.replace(ode_solver=solver, rtol=1e-8, atol=1e-10))
    assert result.solver["solver"] == solver
    assert np.max(np.abs(result.s - reference.s)) < 1e-5
    assert np.max(np.abs(result.beta_deg - reference.beta_deg)) < 1e-3


def test_the_closed_form_accelerations_solve_the_mass_matrix():
    # rhs solves M(beta) qdd = Q - k by the arrowhead's Schur complement; against the dense solve at
    # states across the swing (beta to +-80 deg) and the drum running.
    cw = load_cableway(None, [])
    p = ode.parameters(cw)
    rng = np.random.default_rng(3)
    for _ in range(50):
        y = rng.normal(size=6) * np.array([1.0, 0.01, 0.7, 2.0, 0.1, 1.5])
        t = rng.uniform(0.0, 5.0)
        dense = np.linalg.solve(ode.mass_matrix(p, y[2]), ode.generalized_forces(p, t, y))
        got = ode.rhs(t, y, p)
        assert np.array_equal(got[:3], y[3:])
        assert np.allclose(got[3:], dense, rtol=1e-12, atol=1e-12 * np.max(np.abs(dense)))
