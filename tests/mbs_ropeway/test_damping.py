"""Rope damping: the uniformly damped rope's free vibration decays at c / (2 mu)."""

from free_vibration import free_decay

from mbs_ropeway.model import simulate

C = 5.0  # N s/m^2: decay rate 0.39 1/s


def test_the_free_vibration_decays_at_c_over_two_mu():
    # The distributed damping is lumped into vertical nodal dampers (c times the node's length of rope):
    # the low modes decay at c / (2 mu) = 0.3906 1/s. Fitted from the free vibration (tests/free_vibration.py):
    # measured 0.39049 (3.4e-4 low). Tolerance 0.5 %: the lumping and the generalized-alpha's numerical
    # damping of the modes below 10 Hz (spectral radius 0.5, step 1 ms) may shift it by a few 1e-4, a wrong
    # lumping length or a lost damper by tens of per cent.
    sigma, expected = free_decay(simulate, C)
    print(f"decay rate {sigma:.6f} 1/s, c/(2 mu) = {expected:.6f}")
    assert abs(sigma / expected - 1) < 5e-3
