"""Rope damping: every mode of the uniformly damped string decays at c / (2 mu)."""

from free_vibration import free_decay

from galerkin.model import simulate

C = 5.0  # N s/m^2: decay rate 0.39 1/s, the free vibration falls to a third over 3 s


def test_the_free_vibration_decays_at_c_over_two_mu():
    # M = mu L / 2 and C = c L / 2 per mode: each mode decays at exactly c / (2 mu) = 0.3906 1/s. Fitted from
    # the free vibration (tests/free_vibration.py): measured 0.39057 (1.5e-4); tolerance 1e-3.
    sigma, expected = free_decay(simulate, C, ["galerkin.modes=64"])
    print(f"decay rate {sigma:.6f} 1/s, c/(2 mu) = {expected:.6f}")
    assert abs(sigma / expected - 1) < 1e-3
