"""The point-force laws as one small linear system per state (batched over leading axes).

Points j carry upward forces F_j on the rope. With the series deflection
w_N = phi^T T and the residual compliance R (galerkin.residual; zero for the
plain series) the deflection there is w = w_N + R F, and each law reads

- contact (unilateral, galerkin.contact): F_j = k_j (y_j - w_j) + d_j while
  that is > 0 and the penetration y_j - w_j > 0, else F_j = 0 (d_j: contact
  damping times the series penetration rate);
- spring (bilateral, the cabin suspension): F_j = k_j (y_j - w_j);
- given: F_j = f_j (the weight of a "force" cabin, or 0 once it has left);
- rigid (the "mass" cabin on the tail, ``own`` = 0, k = 1): w_j = y_j, i.e.
  R_j F = y_j - w_N,j: the mass coordinate y_j is held to the corrected
  rope point, and its force is what the tail's compliance R_jj carries.

On an active set A the forces solve (diag(own) + diag(k 1_A) R) F = 1_A (k
(y - w_N) + d) + f, own = 1 but on rigid rows. Without damping this is an
LCP with a P-matrix (R + 1/k is positive definite; for a rigid row R_jj > 0
off the anchors), so exactly one active set is consistent: the set of the
series gaps is tried first and iterated, and all sets are tried if that cycles.
With contact damping a state can have no consistent set; such a contact is
then held at zero penetration (:func:`_pinned`).
"""

from __future__ import annotations

from itertools import product

import numpy as np
from scipy.linalg.lapack import dgesv

from galerkin.contact import contact_force, presses
from ropeway_spec.errors import SolverError


def _solve(R, gap, k, d, active, given, force, own=1.0):
    """Forces and the law matrix on a given active set."""
    on = active & ~given
    A = _diag(own, active, gap.shape[-1]) + (k * on)[..., :, None] * R
    b = np.where(on, contact_force(k, gap, d), 0.0) + np.where(given, force, 0.0)
    return np.linalg.solve(A, b[..., None])[..., 0], A


def _diag(own, active, r):
    """The law matrix's own-force part: 1 per row, own on the active rows."""
    return np.eye(r) * np.where(active, own, 1.0)[..., None, :]


def _consistent(R, gap, k, d, F, unilateral, given):
    """The active set the forces F imply (contacts pressing and penetrating)."""
    pen = gap - np.einsum("...ij,...j->...i", R, F)
    return np.where(unilateral, presses(pen, contact_force(k, pen, d)), ~given)


def solve_forces(R, gap, k, d, unilateral, given, force, own=1.0):
    """Point forces F (..., r), their active set and law matrix (..., r, r).

    R (..., r, r) compliance, m/N; gap = y - w_N (..., r), m; k (..., r), N/m;
    d (..., r), N; unilateral, given (..., r) bool; force (..., r) given values, N;
    own (..., r): 1, or 0 on the rigid rows (bilateral, k = 1).
    """
    if gap.shape[-1] == 0:  # no point forces: nothing to solve
        return np.zeros(gap.shape), np.zeros(gap.shape, bool), np.zeros(R.shape)
    if gap.ndim == 1:
        return _solve_one(R, gap, k, d, unilateral, given, force, own)
    active = np.where(unilateral, gap > 0, ~given)
    for _ in range(4):
        F, A = _solve(R, gap, k, d, active, given, force, own)
        new = _consistent(R, gap, k, d, F, unilateral, given)
        if np.array_equal(new, active):
            return F, active, A
        active = new
    return _enumerate(R, gap, k, d, unilateral, given, force, own)


def mirror(side: float | np.ndarray, contacts: int, width: int) -> np.ndarray:
    """Signs (width,) that turn hold-down contacts (side -1, the first ``contacts`` rows) into contacts from above.

    ``side``: one side for every contact, or each contact's (several towers).

    A roller over the rope presses while its penetration w - y > 0 and pushes the
    rope down: the law of a contact from above in the mirrored quantities s gap,
    s R s and s d, its force s F. The other rows (the cabin) keep sign 1.
    """
    sign = np.ones(width)
    sign[:contacts] = side
    return sign


def solve_sided(sign, R, gap, k, d, unilateral, given, force, own=1.0):
    """:func:`solve_forces` with rows mirrored by ``sign`` (:func:`mirror`): upward forces F, active set, law matrix.

    The law matrix is the mirrored problem's: dF = sign * A^-1 (sign * d(rhs)).
    """
    mirrored = R * sign[:, None] * sign[None, :]
    F, active, A = solve_forces(mirrored, sign * gap, k, sign * d, unilateral, given, force, own)
    return sign * F, active, A


def _solve_one(R, gap, k, d, unilateral, given, force, own=1.0):
    """solve_forces at one state: the same iteration without the batch machinery."""
    bilateral = ~(unilateral | given)
    active = (unilateral & (gap > 0)) | bilateral
    known, drive = given * force, contact_force(k, gap, d)
    for _ in range(4):
        b = active * drive + known
        A = (k * active)[:, None] * R
        A.flat[:: len(gap) + 1] += np.where(active, own, 1.0)
        *_, F, info = dgesv(A, b)  # LAPACK directly: a tiny system
        if info:
            raise SolverError("point forces: singular law matrix")
        pen = gap - R @ F
        new = (unilateral & presses(pen, contact_force(k, pen, d))) | bilateral
        if (new == active).all():
            return F, active, A
        active = new
    return _enumerate(R, gap, k, d, unilateral, given, force, own)


def _enumerate(R, gap, k, d, unilateral, given, force, own=1.0):
    """Try every active set of the contacts; keep the consistent one per state."""
    F_out, act_out = np.zeros(gap.shape), np.zeros(gap.shape, bool)
    A_out, found = np.zeros(R.shape), np.zeros(gap.shape[:-1], bool)
    contacts = np.flatnonzero(np.broadcast_to(unilateral, gap.shape).reshape(-1, gap.shape[-1]).any(axis=0))
    for choice in product((False, True), repeat=len(contacts)):
        active = ~np.broadcast_to(given, gap.shape).copy()
        active[..., contacts] = choice
        active &= ~given
        F, A = _solve(R, gap, k, d, active, given, force, own)
        ok = np.all(_consistent(R, gap, k, d, F, unilateral, given) == active, axis=-1) & ~found
        F_out[ok], act_out[ok], A_out[ok] = F[ok], active[ok], A[ok]
        found |= ok
    if not found.all():
        _pinned(R, gap, k, d, unilateral, given, force, (F_out, act_out, A_out), found, contacts, own)
    return F_out, act_out, A_out


def _pinned(R, gap, k, d, unilateral, given, force, out, found, contacts, own=1.0):
    """States with no consistent set (only with contact damping: a contact whose
    damping force d > 0 would push it off as soon as it penetrates): such a
    contact is held at zero penetration with a force in [0, d], the set-valued
    limit of the law. Its row k R_j F = k gap_j keeps the law matrix's scaling.
    """
    F_out, act_out, A_out = out
    for modes in product((0, 1, 2), repeat=len(contacts)):  # off, law, pinned
        if 2 not in modes:
            continue
        active = ~np.broadcast_to(given, gap.shape).copy()
        pinned = np.zeros(gap.shape, bool)
        active[..., contacts] = [m > 0 for m in modes]
        pinned[..., contacts] = [m == 2 for m in modes]
        active &= ~given
        F, A = _solve(R, gap, k, d, active & ~pinned, given, force, own)
        A = np.where(pinned[..., None], k[..., None] * R, A)
        b = np.where(active & ~pinned, contact_force(k, gap, d), 0.0) + np.where(given, force, 0.0)
        b = np.where(pinned, k * gap, b)
        F = np.linalg.solve(A, b[..., None])[..., 0]
        pen = gap - np.einsum("...ij,...j->...i", R, F)
        law = active & ~pinned
        ok = (
            np.all(~law | presses(pen, F), axis=-1)
            & np.all(~pinned | ((F >= 0) & (F <= np.maximum(d, 0.0))), axis=-1)
            & np.all(
                active | ~np.broadcast_to(unilateral, gap.shape) | ~presses(pen, contact_force(k, pen, d)), axis=-1
            )
            & ~found
        )
        F_out[ok], act_out[ok], A_out[ok] = F[ok], active[ok], A[ok]
        found |= ok
    if not found.all():
        raise SolverError("point forces: no consistent contact set (unilateral contact with damping)")
