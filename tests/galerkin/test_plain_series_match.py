"""The bench's plain row: the plain RK45 series reaches the default's accuracy at PLAIN_MODES."""

import pytest

from ropeway_xcheck.bench_galerkin import CONVERGED_MODES, PLAIN_MODES, _error, _simulate


@pytest.mark.slow
def test_the_plain_series_at_the_bench_modes_is_as_accurate_as_the_default():
    # `ropeway bench` states the default's gain against the plain solve_ivp series (RK45,
    # no residual flexibility) at the mode count where both are equally accurate against
    # the converged answer (the default at 4096 modes; the scaling table's metric): the
    # plain series there within the default's errors (measured 4.17 % / 0.214 % against
    # 4.67 % / 0.272 %), and at half the modes not (10 % / 0.54 %). About a minute.
    fine = _simulate([f"galerkin.modes={CONVERGED_MODES}"])
    default = _simulate([])

    def errors(result):
        return _error(result.sheave_forces, fine.sheave_forces), _error(result.probe_w, fine.probe_w)

    plain = ["galerkin.solver=RK45", "galerkin.residual_flexibility=false"]
    at_bench = errors(_simulate([f"galerkin.modes={PLAIN_MODES}", *plain]))
    at_half = errors(_simulate([f"galerkin.modes={PLAIN_MODES // 2}", *plain]))
    reference = errors(default)
    assert all(a <= d for a, d in zip(at_bench, reference)), (at_bench, reference)
    assert all(a > d for a, d in zip(at_half, reference)), (at_half, reference)
