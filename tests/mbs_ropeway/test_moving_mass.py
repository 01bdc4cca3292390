"""The inertial mass on the carriage crossing the bare string, against the exact moving-mass solution."""

from __future__ import annotations

import math

import pytest

from mbs_ropeway.model import simulate
from ropeway_spec.scenario import load_scenario
from validation import exact, metrics, tolerances

L, S, MU = 100.0, 196200.0, 6.4


@pytest.mark.parametrize("mass, speed", [(400.0, 20.0), (400.0, 40.0)])
def test_mass_matches_the_exact_solution(mass, speed):
    # 200 elements, step 1 ms, until the first reflection returns. The deflection under the mass
    # to the report's 0.5 % (measured 0.11 % and 0.05 %: first order in the element length,
    # EI = 100 N m^2 smoothing the kink); the 20 Hz filtered force to its 2 % (measured 0.46 %
    # and 1.02 %; raw it rings +-16 % as the carriage crosses the nodes).
    t_r = exact.first_reflection_time(L, S, MU, speed)
    sc = load_scenario(
        "bare-string",
        [
            "cabin.load=mass",
            "cabin.position=0",
            f"cabin.mass={mass}",
            f"cabin.speed={speed}",
            f"simulation.duration={math.floor(t_r * 1000) / 1000}",
            "simulation.output_step=0.001",
        ],
    )
    w_check, f_check = metrics.moving_mass_checks("test", sc, simulate(sc))
    assert w_check.difference < tolerances.MOVING_MASS_DEFLECTION_REL, w_check
    assert f_check.difference < tolerances.MOVING_MASS_FORCE_REL, f_check
