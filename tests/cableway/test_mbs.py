"""The cable-way cabin built in Exudyn (cableway.mbs)."""

import math

import numpy as np
import pytest

from cableway import mbs
from cableway.params import MBS_SOLVERS, load_cableway

#: Displaced, undriven, undamped: the energy case.
FREE = {"w0": 0.0, "d": 0.0, "Dbeta": 0.0, "s_offset": 0.05, "u_offset": 0.02, "beta_offset": 20.0}


@pytest.mark.parametrize("alpha", [35.0, 70.0])
def test_static_solve_finds_the_closed_form_equilibrium(alpha):
    # Exudyn's static solve from the undeformed reference, against the normal
    # and tangential force balance: s0 = -(m1+m2+m3) g sin(a)/cs,
    # u0 = (m2+m3) g cos(a)/cf (the seed's m3-only u0 is 1e-3 m away). Linear
    # springs: Newton ends at round-off, 1e-12 m.
    cw = load_cableway(None, [f"cableway.alpha={alpha}", "cableway.duration=0.05"])
    result = mbs.simulate(cw)
    a = math.radians(alpha)
    assert result.s[0] == pytest.approx(cw.s0, abs=1e-12)
    assert result.u[0] == pytest.approx((cw.m2 + cw.m3) * cw.g * math.cos(a) / cw.cf, abs=1e-12)
    assert abs(result.beta_deg[0]) < 1e-8


def test_static_start_is_held_with_the_drum_off():
    # Without the static solve's stabilising spring the start must still be at
    # rest: nothing moves by more than round-off (1e-12 m, 1e-9 deg) in 8 s.
    cw = load_cableway(None, ["cableway.w0=0"])
    result = mbs.simulate(cw)
    assert np.max(np.abs(result.s - result.s[0])) < 1e-12
    assert np.max(np.abs(result.u - result.u[0])) < 1e-12
    assert np.max(np.abs(result.beta_deg)) < 1e-9


def test_energy_is_conserved_to_second_order_in_the_step():
    # Dampers and drum off, system displaced. Generalized-alpha with spectral
    # radius 1 (the trapezoidal rule) conserves energy up to an O(h^2) error:
    # measured 1.4e-5 of the 433 J put in at h = 1 ms and 3.5e-6 at 0.5 ms, so
    # the limit is 1e-5 at 0.5 ms and the observed order must be 2 within 0.2.
    cw = load_cableway().replace(**FREE)
    rest = mbs.energy(cw, mbs.run(cw.replace(s_offset=0.0, u_offset=0.0, beta_offset=0.0, duration=0.02)))[0]
    drift = {}
    for h in (1e-3, 5e-4):
        energy = mbs.energy(cw, mbs.run(cw.replace(mbs_step=h)))
        drift[h] = np.max(np.abs(energy - energy[0])) / (energy[0] - rest)
    assert drift[5e-4] < 1e-5
    assert math.log2(drift[1e-3] / drift[5e-4]) == pytest.approx(2.0, abs=0.2)


@pytest.fixture(scope="module")
def strict_ode():
    """The hand-derived equations at rtol 1e-10 (the independent reference), 2 s of the default run."""
    from cableway import ode

    return ode.simulate(
        load_cableway(None, ["cableway.duration=2.0"]).replace(ode_solver="DOP853", rtol=1e-10, atol=1e-12)
    )


@pytest.mark.parametrize("solver", MBS_SOLVERS)
def test_every_integrator_by_name_agrees_with_the_strict_ode_model(solver, strict_ode):
    # Each Exudyn integrator at the default step against the other formulation at rtol 1e-10, at the
    # section's agreement limits (tolerances.AGREE_M, AGREE_DEG: 1e-4 m, 1e-2 deg).
    from validation import tolerances

    cw = load_cableway(None, ["cableway.duration=2.0", f"cableway.mbs_solver='{solver}'"])
    result = mbs.simulate(cw)
    assert result.solver["solver"] == solver and result.model == "mbs"
    assert np.array_equal(result.t, strict_ode.t)
    ds, db = np.max(np.abs(result.s - strict_ode.s)), np.max(np.abs(result.beta_deg - strict_ode.beta_deg))
    print(f"{solver}: {ds:.2e} m, {db:.2e} deg")
    assert ds < tolerances.AGREE_M and db < tolerances.AGREE_DEG


def test_step_is_reduced_to_divide_the_output_step_and_outputs_fall_on_the_grid():
    cw = load_cableway(None, ["cableway.mbs_step=3e-4", "cableway.duration=0.1"])
    assert mbs.step_size(cw) == pytest.approx(0.01 / 34)
    result = mbs.simulate(cw)
    assert np.array_equal(result.t, np.arange(11) * 0.01)
