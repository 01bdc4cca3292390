"""Convergence in the number of modes N, with the observed order (log-log slope)."""

import numpy as np
import pytest

from galerkin.model import simulate, solve_static
from ropeway_spec.scenario import load_scenario
from validation import exact

L, S, MU, G = 100.0, 196200.0, 6.4, 9.81
SPRINGS = [(50.0, 0.0, 1e6), (60.0, 0.0, 1e6)]


def fmt(values):
    """Short text of a list of errors."""
    return ", ".join(f"{e:.3g}" for e in values)


def observed_order(ns, errors):
    """Slope of log(error) over log(N) by least squares."""
    return float(np.polyfit(np.log(ns), np.log(errors), 1)[0])


def static_error(n, load="force", residual=False):
    st = solve_static(
        load_scenario(
            "level1",
            [
                "rope.bending_stiffness=0",
                f"galerkin.modes={n}",
                f"cabin.load={load}",
                f"galerkin.residual_flexibility={str(residual).lower()}",
            ],
        )
    )
    w_ref, _ = exact.string_static(st.x, L, S, MU, G, springs=SPRINGS, loads=[(25.0, 400 * G)])
    return np.max(np.abs(st.w - w_ref))


def test_static_point_load_converges_first_order():
    # The plain truncated series (galerkin.residual_flexibility = false).
    # Point forces put kinks in w: the sine coefficients fall like 1/n^2, so the
    # error at the kinks falls like 1/N (order 1); accept 0.9..1.1.
    ns = np.array([16, 32, 64, 128, 256])
    errors = [static_error(n) for n in ns]
    order = observed_order(ns, errors)
    print(f"static point load: max error {fmt(errors)} -> observed order {-order:.3f}")
    assert -1.1 < order < -0.9


def test_static_point_load_with_residual_flexibility_converges_second_order():
    # The point forces' tails restored, the error is the self-weight series' alone:
    # order 2 as in test_self_weight_converges_second_order; accept 1.9..2.1.
    ns = np.array([16, 32, 64, 128])
    errors = [static_error(n, residual=True) for n in ns]
    order = observed_order(ns, errors)
    print(f"static point load, residual flexibility: max error {fmt(errors)} -> observed order {-order:.3f}")
    assert -2.1 < order < -1.9


def test_self_weight_converges_second_order():
    # A smooth load: coefficients fall like 1/n^3, the max error like 1/N^2; accept 1.9..2.1.
    ns = np.array([8, 16, 32, 64, 128])
    errors = []
    for n in ns:
        st = solve_static(
            load_scenario("bare-string", ["cabin.load=none", "rope.bending_stiffness=0", f"galerkin.modes={n}"])
        )
        errors.append(np.max(np.abs(st.w - exact.self_weight(st.x, L, S, MU, G))))
    order = observed_order(ns, errors)
    print(f"self-weight: max error {fmt(errors)} -> observed order {-order:.3f}")
    assert -2.1 < order < -1.9


def moving_force_error(n, duration=0.8):
    """Max error at the probes of the bare-string moving force against the converged series."""
    sc = load_scenario(
        "bare-string",
        [
            "rope.bending_stiffness=0",
            f"galerkin.modes={n}",
            f"simulation.duration={duration}",
            "galerkin.rtol=1e-8",
            "galerkin.atol=1e-11",
        ],
    )
    r = simulate(sc)
    moving = r.probe_w - exact.self_weight(r.probe_x, L, S, MU, G)
    ref = exact.moving_force_modal(r.probe_x, r.t, L, S, MU, 400 * G, 20.0, modes=4000)
    return np.max(np.abs(moving - ref))


@pytest.mark.slow
def test_moving_force_converges_in_modes():
    # Away from the load the dynamic tail decays like 1/N^2 (exact.moving_force_modal);
    # the probes are crossed by the load, so the observed order lies between 1 and 2.
    ns = np.array([16, 32, 64, 128])
    errors = [moving_force_error(n) for n in ns]
    order = observed_order(ns, errors)
    print(f"moving force at probes: max error {fmt(errors)} -> observed order {-order:.3f}")
    assert order < -0.9


@pytest.mark.slow
def test_moving_mass_converges_like_the_force():
    # The inertial moving mass has no closed form; its deflection under the cabin
    # must settle as N grows: successive differences shrink at least like 1/N.
    ns = [16, 32, 64, 128]
    w = []
    for n in ns:
        r = simulate(
            load_scenario("bare-string", ["cabin.load=mass", f"galerkin.modes={n}", "simulation.duration=4.0"])
        )
        w.append(r.rope_w_at_cabin)
    diffs = [np.max(np.abs(a - b)) for a, b in zip(w[1:], w[:-1])]
    order = observed_order(ns[1:], diffs)
    print(f"moving mass: successive differences {fmt(diffs)} -> observed order {-order:.3f}")
    assert order < -0.8
