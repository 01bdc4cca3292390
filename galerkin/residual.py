"""Residual flexibility: the static compliance of the modes beyond N.

N sine modes make a point force's own compliance too small by the tail

    R(a, b) = G(a, b) - sum_{n <= N} sin(k_n a) sin(k_n b) / K_n,

G the pinned string's Green's function (unit upward force, tension S):
G(a, b) = min(a, b) (L - max(a, b)) / (S L). R is about L / (pi^2 S N) on
the diagonal (8e-7 m/N for the reference rope at N = 64, as large as a
contact's own compliance 1/k_c = 1e-6 m/N) and falls off within ~L/N of it.
The tail modes respond quasi-statically to point forces F_j at p_j, so

    w(x) = phi(x)^T T + sum_j R(x, p_j) F_j.

K_n here is the string's S k_n^2 L / 2: the tail of G is the string's, and
bending adds EI k_n^2 / S to the tail's stiffness (2e-3 at n = 64 for EI =
100 N m^2), a 1e-3 relative effect on the point compliance, neglected.

With a stepped tension (galerkin.modes.TensionSteps) every formula holds about
the modes' coordinate xi(x) with tension S and length xi(L): positions are
mapped there and slopes carry dxi/dx.
"""

from __future__ import annotations

import math

import numpy as np

from galerkin.modes import ModalBasis


def string_green(xa: np.ndarray, xb: np.ndarray, span: float, tension: float) -> np.ndarray:
    """G(a, b) elementwise over broadcast xa, xb, m/N."""
    lo, hi = np.minimum(xa, xb), np.maximum(xa, xb)
    return lo * (span - hi) / (tension * span)


def string_stiffness(modes: ModalBasis) -> np.ndarray:
    """Modal stiffnesses of the string without bending, S k_n^2 L / 2, N/m."""
    return modes.tension * modes.k**2 * modes.xi_span / 2.0


def compliance_rows(
    xa: np.ndarray, xb: np.ndarray, rows_a: np.ndarray, rows_b: np.ndarray, modes: ModalBasis
) -> np.ndarray:
    """R(xa_i, xb_j) from given shape rows (..., na, N), (..., nb, N): shape (..., na, nb), m/N."""
    xa, xb = modes.xi(xa), modes.xi(xb)
    green = string_green(xa[..., :, None], xb[..., None, :], modes.xi_span, modes.tension)
    scaled = rows_a * modes.inverse_string_stiffness
    if scaled.ndim > 2:  # a stack of small products (one per state): einsum, not a gemm per state
        return green - np.einsum("...an,...bn->...ab", scaled, rows_b)
    return green - scaled @ np.swapaxes(rows_b, -1, -2)


def compliance(xa: np.ndarray, xb: np.ndarray, modes: ModalBasis) -> np.ndarray:
    """R(xa_i, xb_j), shape (..., na, nb), m/N (leading axes of xa, xb broadcast)."""
    return compliance_rows(xa, xb, modes.shapes(xa), modes.shapes(xb), modes)


#: States per block of :func:`deflection`.
BLOCK = 128


def deflection(
    modes: ModalBasis,
    T: np.ndarray,
    x: np.ndarray,
    points: np.ndarray,
    forces: np.ndarray,
    point_rows: np.ndarray | None = None,
) -> np.ndarray:
    """w(x) = phi(x)^T T + sum_j R(x, p_j) F_j at fixed x, m.

    T (N,) or (nt, N); points, forces (r,) or (nt, r) (upward forces on the
    rope, N); returns (len(x),) or (nt, len(x)). The partial sum of R folds
    into the amplitudes, so the cost is that of the plain series.
    ``point_rows``: modes.shapes(points) if the caller has them.
    """
    points, forces = np.asarray(points, float), np.asarray(forces, float)
    rows = modes.shapes(points) if point_rows is None else point_rows
    shapes = modes.shapes(x)
    x, points = modes.xi(x), modes.xi(points)  # G's closed form about xi
    span = modes.xi_span
    scale = 1.0 / (modes.tension * span)
    # G(x, p) F = x (L - p) F - L max(x - p, 0) F: its first part is one more column of the product
    folded = np.empty((*T.shape[:-1], T.shape[-1] + 1))
    folded[..., :-1] = T
    for j in range(points.shape[-1]):  # the partial sums of R, one point at a time
        folded[..., :-1] -= (forces[..., j, None] * modes.inverse_string_stiffness) * rows[..., j, :]
    folded[..., -1] = np.sum(forces * (span - points), axis=-1) * scale
    w = folded @ np.ascontiguousarray(np.concatenate([shapes, x[:, None]], axis=1).T)
    if T.ndim == 1:
        _kinks(w, x, points, forces * (span * scale))
    for a in range(0, len(T) if T.ndim > 1 else 0, BLOCK):  # blocks of states: temporaries in the cache
        _kinks(w[a : a + BLOCK], x, points[a : a + BLOCK], forces[a : a + BLOCK] * (span * scale))
    return w


def _kinks(w: np.ndarray, x: np.ndarray, points: np.ndarray, weights: np.ndarray) -> None:
    """w -= sum_j weights_j max(x - p_j, 0) in place (the kinks of G(x, p) under the point forces), m."""
    buffer = np.empty_like(w)
    for j in range(points.shape[-1]):
        np.subtract(x, points[..., j, None], out=buffer)
        np.maximum(buffer, 0.0, out=buffer)
        buffer *= weights[..., j, None]
        w -= buffer


def slope(
    modes: ModalBasis,
    T: np.ndarray,
    x: float,
    points: np.ndarray,
    forces: np.ndarray,
    point_rows: np.ndarray | None = None,
    factor: float | None = None,
) -> float:
    """dw/dx at x of phi^T T + sum_j R(x, p_j) F_j, the mean of both sides at a kink (x = p_j), 1.

    ``point_rows``: modes.shapes(points) if the caller has them; ``factor``: dxi/dx to take (a sheave's
    step factor, galerkin.modes.TensionSteps.step_factors), else the position's.
    """
    points, forces = np.asarray(points, float), np.asarray(forces, float)
    rows = modes.shapes(points) if point_rows is None else point_rows
    folded = T - (forces @ rows) * modes.inverse_string_stiffness
    along = modes.slopes(np.array([x]), None if factor is None else np.array([factor]))[0]
    return float(along @ folded + np.sum(forces * green_slopes(modes, x, points, factor)))


def green_slopes(modes: ModalBasis, x: float | np.ndarray, points: np.ndarray, factor=None) -> np.ndarray:
    """d/dx G(x, p_j) at x for each point, the mean of both sides at x = p_j, 1/N (x and points broadcast;
    ``factor``: dxi/dx to take, broadcast as x, else the position's)."""
    factor = modes.xi_slope(x) if factor is None else factor
    x, points, span = modes.xi(x), modes.xi(points), modes.xi_span
    kink = np.where(x < points, span - points, np.where(x > points, -points, span / 2 - points))
    kink = np.where((points > 0) & (points < span), kink, 0.0)  # G(x, p) = 0 for a point on an anchor
    return factor * kink / (modes.tension * span)


def leibniz(levels: int) -> np.ndarray:
    """C[m, i, j] = binom(m, i) where i + j = m, else 0: d^m (a b) = sum C[m, i, j] a^(i) b^(j)."""
    C = np.zeros((levels, levels, levels))
    for m in range(levels):
        for i in range(m + 1):
            C[m, i, m - i] = math.comb(m, i)
    return C


def compliance_levels(
    positions: np.ndarray,
    rows: np.ndarray,
    modes: ModalBasis,
    C: np.ndarray,
    side: float = 1.0,
    scaled_rows: np.ndarray | None = None,
) -> np.ndarray:
    """d^m/dt^m R(p_a(t), p_b(t)) for m < L along moving points, shape (L, r, r), m/N (per s^m).

    positions (L, r): x and its time derivatives of each point; rows (L, r, N):
    the time derivatives of its shape row sin(k x(t)); C = leibniz(L);
    scaled_rows: rows / string_stiffness (if the caller has them). G is
    min (L - max) / (S L) with the order of the points at t; where two points
    pass each other G has a kink (the caller splits its steps there), and
    ``side`` = -1 / +1 gives the order just before / after t.
    """
    levels, r, n = rows.shape
    rate = positions[1] if levels > 1 else 0.0
    key = positions[0] + side * 1e-9 * rate  # 1e-9 s ahead or back: the side of a pass
    first = key[:, None] <= key[None, :]
    lo = np.where(first, positions[:, :, None], positions[:, None, :])
    hi = np.where(first, positions[:, None, :], positions[:, :, None])
    scale = 1.0 / (modes.tension * modes.span)
    if scaled_rows is None:
        scaled_rows = rows / string_stiffness(modes)
    pairs = (scaled_rows.reshape(levels * r, n) @ rows.reshape(levels * r, n).T).reshape(levels, r, levels, r)
    # the Leibniz sums of both parts in one contraction over the level pairs (i, j)
    products = scale * lo[:, None] * hi[None, :] + pairs.transpose(0, 2, 1, 3)
    summed = C.reshape(levels, levels * levels) @ products.reshape(levels * levels, r * r)
    return scale * modes.span * lo - summed.reshape(levels, r, r)
