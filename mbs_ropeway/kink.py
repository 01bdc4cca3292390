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

from dataclasses import dataclass

import numpy as np

from mbs_ropeway.rope import RopeItems

#: Elements of the patch either side of the carriage's element.
PATCH = 4


def _shape(xi: float, h: float) -> np.ndarray:
    """Cubic Hermite shape functions [w0, w0', w1, w1'] at xi in [0, 1] of an element h long."""
    return np.array(
        [1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3, h * (xi**3 - xi**2)]
    )


def _element_stiffness(h: float, tension: float, bending: float) -> np.ndarray:
    """The string's (tension) and the beam's (EI) stiffness of one Hermite element, N/m."""
    geometric = np.array(
        [
            [36, 3 * h, -36, 3 * h],
            [3 * h, 4 * h * h, -3 * h, -h * h],
            [-36, -3 * h, 36, -3 * h],
            [3 * h, -h * h, -3 * h, 4 * h * h],
        ]
    ) * (tension / (30 * h))
    beam = np.array(
        [
            [12, 6 * h, -12, 6 * h],
            [6 * h, 4 * h * h, -6 * h, 2 * h * h],
            [-12, -6 * h, 12, -6 * h],
            [6 * h, 2 * h * h, -6 * h, 4 * h * h],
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
        """The exact string's point compliance less the mesh's at material point ``x_ref`` (m), m/N (>= 0)."""
        k = int(np.clip(np.searchsorted(self.x, x_ref, side="right") - 1, 0, len(self.start) - 1))
        h = self.x[k + 1] - self.x[k]
        xi = min(max((x_ref - self.x[k]) / h, 0.0), 1.0)
        n = _shape(xi, h)
        a = self.start[k] + xi * h
        exact = a * (self.patch[k] - a) / (self.tension * self.patch[k])
        return float(exact - n @ self.flexibility[k] @ n)


def kink_compliance(rope: RopeItems, tension: float, bending: float) -> KinkCompliance:
    """The table of ``rope``'s mesh at horizontal tension S (N) and EI (N m^2)."""
    x = np.asarray(rope.x_ref, float)
    count = len(x) - 1
    flexibility, start, patch = np.zeros((count, 4, 4)), np.zeros(count), np.zeros(count)
    for k in range(count):
        lo, hi = max(0, k - PATCH), min(count, k + PATCH + 1)
        flexibility[k] = _patch_flexibility(x[lo : hi + 1], k - lo, tension, bending)
        start[k], patch[k] = x[k] - x[lo], x[hi] - x[lo]
    return KinkCompliance(x, flexibility, start, patch, float(tension))


def _patch_flexibility(points: np.ndarray, element: int, tension: float, bending: float) -> np.ndarray:
    """The inverse stiffness at ``element``'s freedoms [w0, w0', w1, w1'] of a Hermite string over
    ``points`` with both ends held in w."""
    size = 2 * len(points)
    K = np.zeros((size, size))
    for e in range(len(points) - 1):
        K[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += _element_stiffness(points[e + 1] - points[e], tension, bending)
    free = np.setdiff1d(np.arange(size), [0, size - 2])
    inverse = np.zeros((size, size))
    inverse[np.ix_(free, free)] = np.linalg.inv(K[np.ix_(free, free)])
    return inverse[2 * element : 2 * element + 4, 2 * element : 2 * element + 4]
