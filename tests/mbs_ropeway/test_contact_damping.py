"""Contact damping: the decay it gives the rope on two fixed sheaves, against the exact damped string."""

from free_vibration import contact_decay

from mbs_ropeway.model import simulate


def test_the_contact_dashpots_give_the_exact_decay():
    # The strongest component (1.70 Hz) of the free vibration with the rope on two sheaves through spring-
    # dashpots, against the complex root of the exact string on spring-dashpot supports
    # (validation.exact.damped_supports_root): measured decay +0.38 %, frequency +0.26 % (EI, the wrapped
    # circle); tolerance 1 % on the decay (no rope damping: the dashpots are its only source) and 0.5 % on
    # the frequency (the report's frequency budget).
    f, sigma, f_exact, sigma_exact = contact_decay(simulate)
    print(f"f {f:.5f} Hz (exact {f_exact:.5f}), decay {sigma:.5f} 1/s (exact {sigma_exact:.5f})")
    assert abs(sigma / sigma_exact - 1) < 0.01
    assert abs(f / f_exact - 1) < 0.005
