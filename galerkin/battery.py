"""The roller battery's beams: kinematics and equations of motion of the tree.

Coordinates: the absolute angle theta_b of every beam (CCW +, heap order, see
ropeway_spec.battery). A point fixed in beam b at the vector r in b's frame is
at p = P_0 + sum_{a on the path} Rot(theta_a) s_a + Rot(theta_b) r, with s_a the
vector from beam a's pivot to the end the path goes on through, (+-a_a, d_a).
So dp/dtheta_a = perp(Rot(theta_a) s_a), perp(x, y) = (-y, x), and
d^2p/dt^2 = sum_a theta_a'' dp/dtheta_a - sum_a theta_a'^2 Rot(theta_a) s_a.

Lagrange's equations of the rigid beams (mass m_b at (0, d_b), inertia I_b
about it) and the rollers (point masses at the leaf ends):

    M(theta) theta'' = Q_g + Q_v - G_y^T F - C_rel theta',
    M = sum_bodies m J^T J + diag(I),  Q_g = sum m J^T (0, -g),
    Q_v = sum m J^T sum_a theta_a'^2 Rot(theta_a) s_a,

with the contact forces F_k acting vertically on the rope at the rollers'
tops (the rope pushes the roller down), G_y[k, b] = dy_k/dtheta_b, and the
pivot dampers on the relative rates. With galerkin.roller_push = "normal" the
push on the roller is F_k (t_k, -1), normal to the rope of slope t_k, and G_y
becomes G_y - t_k G_x (G_x[k, b] = dx_k/dtheta_b). For one level M = J_pivot
and the equation is the rocker's of galerkin.supports.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ropeway_spec.battery import beam_count, beam_level
from ropeway_spec.scenario import Support


@dataclass(frozen=True, eq=False)
class Tree:
    """The beams of a battery: every point the model needs as its path vectors.

    A point's path vectors r[p, b] (m) are, in beam b's frame, s_b for the beams
    its path passes and its own vector in the beam that carries it (zero for the
    other beams); rotated by theta_b they sum to the point's offset from the pivot.
    """

    pivot: tuple[float, float]
    """Pivot of the top beam [x, y], m."""
    parent: np.ndarray
    """(nb,) parent beam (-1 for the top beam)."""
    inertia: np.ndarray
    """(nb,) inertia of each beam about its centre of mass, kg m^2."""
    damping: np.ndarray
    """(nb,) pivot damper, N m s/rad."""
    contact_path: np.ndarray
    """(2, nc, nb) path vectors of the rollers' tops (x, y), m."""
    body_path: np.ndarray
    """(2, nbodies, nb) path vectors of the point masses: beam centres of mass, roller axles, m."""
    body_mass: np.ndarray
    """(nbodies,) their masses, kg."""

    @property
    def beams(self) -> int:
        """Number of beams nb."""
        return len(self.parent)

    @property
    def rollers(self) -> int:
        """Number of rollers nc."""
        return self.contact_path.shape[1]


def tree(support: Support) -> Tree:
    """The tree of a battery support."""
    levels, nb = support.level, beam_count(len(support.level))
    lv = [levels[beam_level(b)] for b in range(nb)]
    a = np.array([v.half_spacing for v in lv], float)
    d = np.array([v.axle_height for v in lv], float)
    first_leaf, r = beam_count(len(levels) - 1), support.sheave_radius
    tops, axles = [], []
    for k in range(2 ** len(levels)):
        leaf, side = first_leaf + k // 2, -1.0 if k % 2 == 0 else 1.0
        # the contact point: the roller's top, its bottom for a hold-down roller (support.side)
        tops.append(_path(leaf, nb, a, d, (side * a[leaf], d[leaf] + support.side_sign * r)))
        axles.append(_path(leaf, nb, a, d, (side * a[leaf], d[leaf])))
    centres = [_path(b, nb, a, d, (0.0, d[b])) for b in range(nb)]
    masses = [v.mass for v in lv] + [support.sheave_mass] * len(axles)
    assert support.pivot is not None, "a battery has a pivot"
    return Tree(
        pivot=(support.pivot[0], support.pivot[1]),
        parent=(np.arange(nb) - 1) // 2,
        inertia=np.array([v.inertia for v in lv], float),
        damping=np.array([v.pivot_damping for v in lv], float),
        contact_path=np.stack(tops, axis=1),
        body_path=np.stack(centres + axles, axis=1),
        body_mass=np.array(masses, float),
    )


def _path(beam: int, nb: int, a: np.ndarray, d: np.ndarray, own: tuple[float, float]) -> np.ndarray:
    """(2, nb) path vectors of the point ``own`` (m) of beam ``beam``: s_b of every beam above it."""
    out = np.zeros((2, nb))
    out[:, beam] = own
    child = beam
    while child > 0:
        parent = (child - 1) // 2
        out[:, parent] = (-a[parent] if child % 2 == 1 else a[parent]), d[parent]
        child = parent
    return out


def _segments(path: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World path vectors Rot(theta_b) r (sx, sy), m, shape (..., points, nb)."""
    c, s = np.cos(theta)[..., None, :], np.sin(theta)[..., None, :]
    return c * path[0] - s * path[1], s * path[0] + c * path[1]


def contact_points(tr: Tree, theta: np.ndarray, rate: np.ndarray) -> tuple[np.ndarray, ...]:
    """The rollers' tops and their velocities (x, y, dx/dt, dy/dt), m and m/s, shape (..., nc).

    ``theta``, ``rate``: the beam angles (rad) and their rates (rad/s), shape (..., nb).
    """
    sx, sy = _segments(tr.contact_path, theta)
    rate = rate[..., None, :]
    return (
        tr.pivot[0] + sx.sum(-1),
        tr.pivot[1] + sy.sum(-1),
        -(sy * rate).sum(-1),
        (sx * rate).sum(-1),
    )


def lever_matrix(tr: Tree, theta: np.ndarray, slopes: np.ndarray | None = None) -> np.ndarray:
    """G (nc, nb): d(roller top height)/d theta, m/rad (one state); with the rope's slopes t_k at the
    rollers (the "normal" push) G_y - t_k G_x."""
    sx, sy = _segments(tr.contact_path, theta)
    return sx if slopes is None else sx + np.asarray(slopes)[:, None] * sy


def mass_and_forces(tr: Tree, theta: np.ndarray, rate: np.ndarray, gravity: float) -> tuple[np.ndarray, np.ndarray]:
    """(M (nb, nb) in kg m^2, Q_g + Q_v - C_rel theta' (nb,) in N m) at one state."""
    sx, sy = _segments(tr.body_path, theta)  # dx/dtheta = -sy, dy/dtheta = sx
    m = tr.body_mass[:, None]
    matrix = np.diag(tr.inertia) + (m * sx).T @ sx + (m * sy).T @ sy
    square = rate**2
    cx, cy = sx @ square, sy @ square  # the centripetal part of each point's acceleration, m/s^2
    force = sx.T @ (tr.body_mass * (cy - gravity)) - sy.T @ (tr.body_mass * cx)
    relative = rate - np.where(tr.parent >= 0, rate[np.maximum(tr.parent, 0)], 0.0)
    moment = tr.damping * relative
    force = force - moment
    np.add.at(force, tr.parent[tr.parent >= 0], moment[tr.parent >= 0])  # the reaction on the parent
    return matrix, force


def accelerations(
    tr: Tree, theta: np.ndarray, rate: np.ndarray, forces: np.ndarray, gravity: float, slopes: np.ndarray | None = None
) -> np.ndarray:
    """theta'' (nb,), rad/s^2, with the contact forces ``forces`` (nc,) N up on the rope (``slopes``: the
    rope's at the rollers for the "normal" push, None for the vertical one)."""
    matrix, force = mass_and_forces(tr, theta, rate, gravity)
    return np.linalg.solve(matrix, force - lever_matrix(tr, theta, slopes).T @ forces)


def static_moments(
    tr: Tree, theta: np.ndarray, forces: np.ndarray, gravity: float, slopes: np.ndarray | None = None
) -> np.ndarray:
    """Generalized forces at rest, Q_g - G^T F (nb,), N m: zero at a static equilibrium."""
    _, force = mass_and_forces(tr, theta, np.zeros(tr.beams), gravity)
    return force - lever_matrix(tr, theta, slopes).T @ forces


def force_gain(tr: Tree, theta: np.ndarray, slopes: np.ndarray | None = None) -> np.ndarray:
    """d theta'' / dF (nb, nc) = -M^-1 G^T, rad/(s^2 N) (the Jacobian's contact part; the slopes held)."""
    matrix, _ = mass_and_forces(tr, theta, np.zeros(tr.beams), 0.0)
    return -np.linalg.solve(matrix, lever_matrix(tr, theta, slopes).T)


def slope_gain(tr: Tree, theta: np.ndarray, forces: np.ndarray) -> np.ndarray:
    """d theta'' / dt (nb, nc) of the "normal" push: -M^-1 (dG/dt)^T F, dG/dt_k = G_x row k, rad/s^2."""
    matrix, _ = mass_and_forces(tr, theta, np.zeros(tr.beams), 0.0)
    sy = _segments(tr.contact_path, theta)[1]
    return -np.linalg.solve(matrix, (sy * np.asarray(forces)[:, None]).T)
