"""The compliance a cubic cable element misses under a point load (the oscillator cabin's carriage).

Under a cabin the string kinks; a C1 cubic element cannot, so the cable's
centre line passes above the kink, by a distance proportional to the load
that depends on where in its element the carriage sits: on the reference mesh
(0.5 m elements, 3924 N) 0.47 mm a fifth of an element from a node, 0.62 mm on
a node and 0.75 mm mid-element. A carriage driven along the rope rides on
that scallop, and a stiff suspension turns it into a force ripple at the
element-crossing frequency v / dx (0.3 mm and 1e6 N/m: 300 N peak to peak).

``KinkCompliance`` gives, per material point, the exact string's point
compliance less the cable mesh's (m/N), from a patch of PATCH elements either
side of the carriage's element with the mesh's own lengths, tension S and
bending stiffness EI, both ends held, against the string a b / (S l) on that
patch (the difference is local: 3 elements either side hold it to 1e-3, and a
support on a node changes nothing). The suspension spring in series with it,
k / (1 + k c), puts the cabin where it hangs from the exact string's kink.
Horizontal lengths and the horizontal tension: on an incline the error across
the rope, over the cosine of the slope, is the vertical one at the driven x,
and both carry one cosine.

A sheave's hinge (two nodes, free slopes) is taken as an ordinary node. The
hinge can kink, so the static table would dip to 0 over a tenth of an element
either side of it; the carriage crosses that dip in 2.5 ms at 20 m/s, faster
than an element's shape follows (its own modes lie near 200 Hz), and the
quasi-static dip then pulsed the suspension at every sheave crossing: the
reference's multibody step study (filtered sheave-2 force, 1 ms against 0.25
ms) 2.52 % with the dip, 2.48 % without, 2.36 % without the compliance at all;
the line within 0.3 % either way. Statically the cabin then hangs up to c F
(0.6 mm on the reference) below the exact kink when it stands on a sheave.
"""

from __future__ import annotations

import bisect
import functools
from dataclasses import dataclass

import numpy as np

from mbs_ropeway.rope import RopeItems

#: Elements of the patch either side of the carriage's element.
PATCH = 4


def _element_stiffness(h: np.ndarray, tension: float, bending: float) -> np.ndarray:
    """The string's (tension) and the beam's (EI) stiffness of Hermite elements of lengths ``h`` (any
    shape), N/m: shape (*h.shape, 4, 4)."""
    h = np.asarray(h, float)[..., None, None]
    one, hh = np.ones_like(h), h * h
    geometric = np.block(
        [
            [36 * one, 3 * h, -36 * one, 3 * h],
            [3 * h, 4 * hh, -3 * h, -hh],
            [-36 * one, -3 * h, 36 * one, -3 * h],
            [3 * h, -hh, -3 * h, 4 * hh],
        ]
    ) * (tension / (30 * h))
    beam = np.block(
        [
            [12 * one, 6 * h, -12 * one, 6 * h],
            [6 * h, 4 * hh, -6 * h, 2 * hh],
            [-12 * one, -6 * h, 12 * one, -6 * h],
            [6 * h, 2 * hh, -6 * h, 4 * hh],
        ]
    ) * (bending / h**3)
    return geometric + beam


@dataclass(frozen=True)
class KinkCompliance:
    """Per element: the patch's flexibility at the element's four freedoms and where the element lies in it."""

    x: np.ndarray
    """Mesh points' reference x, m."""
    flexibility: np.ndarray
    """(elements, 4, 4) the patch's inverse stiffness at each element's freedoms, m/N."""
    start: np.ndarray
    """(elements,) distance from the patch's left end to the element's first point, m."""
    patch: np.ndarray
    """(elements,) the patch's length, m."""
    tension: float
    """Horizontal tension S, N."""

    def at(self, x_ref: float) -> float:
        """The exact string's point compliance less the mesh's at material point ``x_ref`` (m), m/N (>= 0).

        Plain floats: it runs before every step of a run (numpy's scalar calls cost 0.1 ms a call).
        """
        x, flexibility, start, patch = self._lists
        k = min(max(bisect.bisect_right(x, x_ref) - 1, 0), len(start) - 1)
        h = x[k + 1] - x[k]
        xi = min(max((x_ref - x[k]) / h, 0.0), 1.0)
        x2, x3 = xi * xi, xi * xi * xi
        n0, n1, n2, n3 = 1 - 3 * x2 + 2 * x3, h * (xi - 2 * x2 + x3), 3 * x2 - 2 * x3, h * (x3 - x2)  # Hermite
        (f00, f01, f02, f03), (f10, f11, f12, f13), (f20, f21, f22, f23), (f30, f31, f32, f33) = flexibility[k]
        quadratic = (
            (n0 * f00 + n1 * f10 + n2 * f20 + n3 * f30) * n0
            + (n0 * f01 + n1 * f11 + n2 * f21 + n3 * f31) * n1
            + (n0 * f02 + n1 * f12 + n2 * f22 + n3 * f32) * n2
            + (n0 * f03 + n1 * f13 + n2 * f23 + n3 * f33) * n3
        )
        a = start[k] + xi * h
        return a * (patch[k] - a) / (self.tension * patch[k]) - quadratic

    @functools.cached_property
    def _lists(self) -> tuple[list, list, list, list]:
        """The table as Python lists (for :meth:`at`)."""
        return self.x.tolist(), self.flexibility.tolist(), self.start.tolist(), self.patch.tolist()


def kink_compliance(rope: RopeItems, tension: float, bending: float) -> KinkCompliance:
    """The table of ``rope``'s mesh at horizontal tension S (N) and EI (N m^2)."""
    x = np.asarray(rope.x_ref, float)
    count = len(x) - 1
    own = np.arange(count)
    lo, hi = np.maximum(0, own - PATCH), np.minimum(count, own + PATCH + 1)
    flexibility = np.zeros((count, 4, 4))
    # patches of one shape (elements, the carriage's element in it) at once: all but 2 PATCH of them alike
    shapes = np.stack([hi - lo, own - lo], axis=1)
    for size, element in np.unique(shapes, axis=0):
        rows = np.flatnonzero((shapes[:, 0] == size) & (shapes[:, 1] == element))
        points = x[lo[rows, None] + np.arange(size + 1)]
        flexibility[rows] = _patch_flexibility(points, int(element), tension, bending)
    return KinkCompliance(x, flexibility, x[:count] - x[lo], x[hi] - x[lo], float(tension))


def _patch_flexibility(points: np.ndarray, element: int, tension: float, bending: float) -> np.ndarray:
    """The inverse stiffness at ``element``'s freedoms [w0, w0', w1, w1'] of Hermite strings over
    ``points`` (patches, point) with both ends held in w: (patches, 4, 4)."""
    patches, size = points.shape[0], 2 * points.shape[1]
    stiffness = _element_stiffness(np.diff(points, axis=1), tension, bending)  # (patches, elements, 4, 4)
    K = np.zeros((patches, size, size))
    for e in range(points.shape[1] - 1):
        K[:, 2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += stiffness[:, e]
    free = np.setdiff1d(np.arange(size), [0, size - 2])
    inverse = np.zeros((patches, size, size))
    inverse[:, free[:, None], free] = np.linalg.inv(K[:, free[:, None], free])
    return inverse[:, 2 * element : 2 * element + 4, 2 * element : 2 * element + 4]
