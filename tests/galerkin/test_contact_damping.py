"""Contact damping: the decay it gives the rope on two fixed sheaves, against the exact damped string.

The plain modal series converges to the exact decay. The default series with the residual flexibility
over-damps: the contact dashpot acts on the series' rate only, not on the quasi-static tail's (README,
"Not corrected: contact damping"), so its decay is too large by a few per cent, shrinking with the modes.
"""

from free_vibration import contact_decay

from galerkin.model import simulate


def test_the_plain_series_converges_to_the_exact_decay():
    # measured (strongest component, 1.70 Hz): decay +1.9 % at 64 modes, +0.39 % at 256; frequency +6e-4 at
    # 256. Tolerance: 1 % on the decay, 0.1 % on the frequency at 256 modes.
    f, sigma, f_exact, sigma_exact = contact_decay(
        simulate, ["galerkin.modes=256", "galerkin.residual_flexibility=false"]
    )
    print(f"f {f:.5f} Hz (exact {f_exact:.5f}), decay {sigma:.5f} 1/s (exact {sigma_exact:.5f})")
    assert abs(sigma / sigma_exact - 1) < 0.01
    assert abs(f / f_exact - 1) < 1e-3


def test_the_residual_tail_over_damps_by_a_bounded_amount_that_shrinks_with_the_modes():
    # measured: decay +8.0 % at 64 modes, +2.0 % at 256 (frequency within 1.6e-4 and 5e-5: the tail
    # corrects the stiffness). The README states this bound: within 10 % at 64 modes.
    errors = []
    for modes in (64, 256):
        f, sigma, f_exact, sigma_exact = contact_decay(simulate, [f"galerkin.modes={modes}"])
        errors.append(sigma / sigma_exact - 1)
        assert abs(f / f_exact - 1) < 5e-4
    print("decay errors", errors)
    assert 0 < errors[1] < errors[0] < 0.10
