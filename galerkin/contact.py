"""The penalty law of a sheave contact, the one definition the whole model uses.

With the penetration p = (contact point height) - w(x_contact), m, the
sheave's force on the rope (up positive) is

    F = k p + d,   d = c dp/dt (the damping force, N),

while the contact presses (p > 0 and F > 0), and F = 0 otherwise: it never
pulls. The static solve (galerkin.static), the point forces of the
right-hand side (galerkin.points) and the modal integrator (galerkin.marcher,
galerkin.modal) all evaluate it here; the integrator differentiates it level
by level, F^(l) = k p^(l) + c p^(l+1), with :func:`law_coefficients`.
"""

from __future__ import annotations

import numpy as np


def contact_force(stiffness, penetration, damping_force=0.0):
    """The law's force k p + d, N (meaningful while :func:`presses`).

    stiffness k, N/m; penetration p, m; damping_force d = c dp/dt, N
    (scalars or broadcasting arrays).
    """
    return stiffness * penetration + damping_force


def presses(penetration, force) -> np.ndarray:
    """Whether a contact is closed: it penetrates (p > 0, m) and its law pushes (F > 0, N)."""
    return (penetration > 0) & (force > 0)


def law_coefficients(stiffness: float, damping: float) -> tuple[float, float]:
    """(dF/dp, dF/d(dp/dt)) of the law: N/m, N s/m (it is linear while it presses)."""
    return contact_force(stiffness, 1.0, damping * 0.0), contact_force(stiffness, 0.0, damping * 1.0)
