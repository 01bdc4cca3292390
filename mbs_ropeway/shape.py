"""The rope's deflection line from ANCF node data (cubic Hermite per element).

An ANCF cable element interpolates position r(s) with cubic Hermite shape
functions of the node positions and slopes r'(s) = dr/ds, s the reference
arc length. The deflection w(x) at a span coordinate x needs the inverse
x(s) = x, found by a few Newton steps per query point.
"""

from __future__ import annotations

import numpy as np


def _basis(
    lam: np.ndarray,
) -> tuple[
    tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
]:
    """Hermite basis functions and their derivatives at local lam in [0, 1]."""
    lam2, lam3 = lam * lam, lam * lam * lam
    values = (2 * lam3 - 3 * lam2 + 1, lam3 - 2 * lam2 + lam, -2 * lam3 + 3 * lam2, lam3 - lam2)
    slopes = (6 * lam2 - 6 * lam, 3 * lam2 - 4 * lam + 1, -6 * lam2 + 6 * lam, 3 * lam2 - 2 * lam)
    return values, slopes


def positions(
    ends: tuple[np.ndarray, np.ndarray], lengths: np.ndarray, element: np.ndarray, lam: np.ndarray
) -> np.ndarray:
    """Rope points at local coordinates ``lam`` of ``element``, m, shape (..., 2).

    ``ends`` holds the absolute [x, y, x', y'] of every element's first and
    second node, each of shape (..., elements, 4); leading axes (time)
    broadcast against ``element`` and ``lam``.
    """
    a, b = ends[0][..., element, :], ends[1][..., element, :]
    ell = lengths[element][..., None]
    (h00, h10, h01, h11), _ = _basis(np.asarray(lam)[..., None])
    return h00 * a[..., :2] + h10 * ell * a[..., 2:] + h01 * b[..., :2] + h11 * ell * b[..., 2:]


def slopes(
    ends: tuple[np.ndarray, np.ndarray], lengths: np.ndarray, element: np.ndarray, lam: np.ndarray
) -> np.ndarray:
    """Slopes dr/ds (s the reference arc length) at local coordinates ``lam`` of ``element``, 1, shape
    (..., 2); ``ends`` as for :func:`positions`."""
    a, b = ends[0][..., element, :], ends[1][..., element, :]
    ell = lengths[element][..., None]
    _, (d00, d10, d01, d11) = _basis(np.asarray(lam)[..., None])
    return (d00 * a[..., :2] + d01 * b[..., :2]) / ell + d10 * a[..., 2:] + d11 * b[..., 2:]


def deflection(
    ends: tuple[np.ndarray, np.ndarray], lengths: np.ndarray, x_ref: np.ndarray, x: np.ndarray, chord: float = 0.0
) -> np.ndarray:
    """Rope height w (absolute, y = 0 at the left anchor) at span points ``x``, m, shape (..., len(x)).

    ``ends`` as for :func:`positions`; each point's element is found from the
    elements' current first-node x (the material may rest an element or more
    from its reference x on a long line); ``x_ref`` (the reference mesh) is kept for the callers;
    points outside the rope's current extent (a counterweight end moves by
    millimetres) get the chord's height ``chord`` x (h/L x; 0 on a level span).
    """
    x = np.asarray(x, dtype=float)
    element = _elements_at(ends[0][..., 0], x, len(lengths))
    a, b = _gather(ends[0], element), _gather(ends[1], element)
    height = _height_basis if element.ndim == 1 else _height_horner
    w = height(a, b, lengths[element], x)
    inside = (x >= ends[0][..., :1, 0]) & (x <= ends[1][..., -1:, 0])
    return np.where(inside, w, chord * x)


def _gather(nodes: np.ndarray, element: np.ndarray) -> np.ndarray:
    """Rows ``element`` of per-element node data ``nodes`` (..., elements, 4): shape element.shape + (4,),
    one row of elements per leading index when ``element`` has them too."""
    if element.ndim == 1:
        return nodes[element]
    flat = np.ascontiguousarray(nodes).reshape(-1, nodes.shape[-1])
    rows = np.arange(flat.shape[0] // nodes.shape[-2]).reshape(element.shape[:-1] + (1,)) * nodes.shape[-2]
    return flat[rows + element]


def _height_basis(a: np.ndarray, b: np.ndarray, ell: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Height w at span points ``x`` of the cubics between node data ``a``, ``b`` ([x, y, x', y'], element
    lengths ``ell``), m: Newton on x(lam) = x through the Hermite basis (one state: the static results keep
    their bits)."""
    lam = np.clip((x - a[..., 0]) / (b[..., 0] - a[..., 0]), 0.0, 1.0)
    for _ in range(4):  # Newton on x(lam) = x; x(lam) is nearly linear
        (h00, h10, h01, h11), (d00, d10, d01, d11) = _basis(lam)
        xs = h00 * a[..., 0] + h10 * ell * a[..., 2] + h01 * b[..., 0] + h11 * ell * b[..., 2]
        dx = d00 * a[..., 0] + d10 * ell * a[..., 2] + d01 * b[..., 0] + d11 * ell * b[..., 2]
        lam = lam - (xs - x) / dx
    (h00, h10, h01, h11), _ = _basis(lam)
    return h00 * a[..., 1] + h10 * ell * a[..., 3] + h01 * b[..., 1] + h11 * ell * b[..., 3]


def _height_horner(a: np.ndarray, b: np.ndarray, ell: np.ndarray, x: np.ndarray) -> np.ndarray:
    """:func:`_height_basis` with each cubic in power form (a time series: 2.6x cheaper, within
    1e-15 m of it)."""
    x0, x1, x2, x3 = _cubic(a, b, ell, 0)
    lam = np.clip((x - x0) / (b[..., 0] - x0), 0.0, 1.0)
    for _ in range(4):
        xs = x0 + lam * (x1 + lam * (x2 + lam * x3))
        lam = lam - (xs - x) / (x1 + lam * (2.0 * x2 + 3.0 * lam * x3))
    w0, w1, w2, w3 = _cubic(a, b, ell, 1)
    return w0 + lam * (w1 + lam * (w2 + lam * w3))


def _cubic(a: np.ndarray, b: np.ndarray, ell: np.ndarray, k: int) -> tuple:
    """Power-series coefficients c0..c3 (m) in lam of coordinate ``k`` (0: x, 1: y) of the
    Hermite cubic between node data ``a`` and ``b`` ([x, y, x', y'], element length ``ell``, m)."""
    p0, t0, t1 = a[..., k], ell * a[..., k + 2], ell * b[..., k + 2]
    d = b[..., k] - p0
    return p0, t0, 3.0 * d - 2.0 * t0 - t1, t0 + t1 - 2.0 * d


def _elements_at(first_x: np.ndarray, x: np.ndarray, count: int) -> np.ndarray:
    """Element holding each point of ``x`` from the elements' first-node x (shape (..., elements)):
    shape (len(x),) for one state, (..., len(x)) per row for several."""
    if first_x.ndim == 1:
        return np.clip(np.searchsorted(first_x, x, side="right") - 1, 0, count - 1)
    rows = first_x.reshape(-1, first_x.shape[-1])
    found = np.stack([np.searchsorted(row, x, side="right") for row in rows]) - 1
    return np.clip(found, 0, count - 1).reshape(first_x.shape[:-1] + x.shape)
