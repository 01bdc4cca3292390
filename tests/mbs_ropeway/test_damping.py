"""Rope damping: the uniformly damped rope's free vibration decays at c / (2 mu)."""

from free_vibration import free_decay
from mbs_ropeway.model import simulate

C = 5.0  # N s/m^2: decay rate 0.39 1/s


def test_the_free_vibration_decays_at_c_over_two_mu():
    # The distributed damping is lumped into vertical nodal dampers (c times the node's length of rope):
    # the low modes decay at c / (2 mu) = 0.3906 1/s. Fitted from the free vibration (tests/free_vibration.py);
    # tolerance 1 %, the numerical damping of the generalized-alpha at spectral radius 0.5 on modes below
    # 10 Hz at 1 ms adds less than that.
    sigma, expected = free_decay(simulate, C)
    print(f"decay rate {sigma:.6f} 1/s, c/(2 mu) = {expected:.6f}")
    assert abs(sigma / expected - 1) < 1e-2
