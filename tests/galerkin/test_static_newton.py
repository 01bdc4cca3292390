"""The beams' Newton solve keeps its derivative while the steps shrink (galerkin.static._newton)."""

import numpy as np

from galerkin import static


def _moments(counter: list[int]):
    # Nearly linear like the beams' moments: a stiff coupled linear part and a small cubic one, root at r.
    rng = np.random.default_rng(3)
    a = rng.normal(size=(6, 6))
    stiffness = -(a @ a.T + 6 * np.eye(6)) * 1e4
    root = np.linspace(-0.15, 0.12, 6)

    def moments(theta):
        counter[0] += 1
        d = theta - root
        return stiffness @ d + 2e4 * d**3

    return moments, root


def test_newton_reaches_the_root_with_few_solves():
    calls = [0]
    moments, root = _moments(calls)
    theta, converged = static._newton(moments, np.zeros(6))
    assert converged
    np.testing.assert_allclose(theta, root, rtol=0, atol=1e-12)
    # 15 limited steps of 0.01 rad to the farthest beam, then a few full ones; a fresh
    # derivative (12 solves) only where the steps stop shrinking: far below 15 x 13
    assert calls[0] < 80, calls[0]


def test_every_step_is_limited_to_the_largest_beam_step():
    calls = [0]
    moments, _ = _moments(calls)
    seen = []

    def recording(theta):
        seen.append(theta.copy())
        return moments(theta)

    static._newton(recording, np.zeros(6))
    steps = np.diff(np.array(seen[::1]), axis=0)
    assert np.abs(steps).max() <= static.MAX_BATTERY_STEP + 1e-7  # the derivative's probes move 1e-7
