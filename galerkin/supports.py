"""The tower: sprung sheaves and the rocker's kinematics.

Contact is a penalty at each sheave's top contact point (the law in
galerkin.contact: F = k_c p + c_c dp/dt while it presses, never pulling; p the
penetration, the contact point height minus w there), solved with the
residual compliance of the truncated modes in galerkin.points.

- fixed: contact points (sheave_x, sheave_top), no coordinates.
- sprung: one coordinate per sheave, y = displacement of its top from
  sheave_top (the unloaded height: the spring preload carries the sheave's own
  weight), m_s y'' = -k_s y - F.
- rocker: one coordinate, the angle phi (CCW +). In the rocker frame the
  contact points are (-a, d + R) and (+a, d + R) (hold-down rollers,
  support.side = "below": (-a, d - R), (a, d - R)), rotated by phi about the
  pivot; the contact forces act vertically there (seed 2.4.3.1); the whole
  rocker mass m_tot = body + 2 sheaves sits at (0, d) rotated, so
  J phi'' = -sum_i (x_i - x_pivot) F_i + m_tot g d sin(phi), J = pivot_inertia.
- battery: one angle per beam (galerkin.battery); a one-level battery is the
  rocker (the same Tower, the same numbers).

Hold-down rollers (side -1): the rope runs under the contact point, the
penetration is w - y and the force on the rope is down; every law is the
same law mirrored (galerkin.points.mirrored), the forces F up on the rope
stay signed inside the model and are reported as magnitudes side * F.

Heights: support heights are absolute (y = 0 at the left anchor); the modes
are about the chord y = (h/L) x (galerkin.modes), so :func:`contact_points`
gives every contact point's height above the chord, and its rate (the
point's rate minus h/L times its horizontal rate): the contact laws compare
that with the series w.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from galerkin import battery
from ropeway_spec.scenario import Scenario, Support


@dataclass(frozen=True, eq=False)
class Tower:
    """Support data in the form the model uses (arrays shape (sheaves,))."""

    kind: str
    """"none", "fixed", "sprung", "rocker" or "battery" (of two levels or more)."""
    contact_stiffness: float
    """k_c, N/m."""
    contact_damping: float
    """c_c, N s/m."""
    sheave_x: np.ndarray
    """fixed/sprung: contact x, m."""
    sheave_top: np.ndarray
    """fixed/sprung: contact height with no rope load, m."""
    spring_stiffness: float = 0.0
    """sprung: k_s, N/m."""
    sheave_mass: float = 0.0
    """sprung: m_s, kg."""
    pivot: tuple[float, float] = (0.0, 0.0)
    """rocker: pivot [x, y], m."""
    frame_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    """rocker: contact points in the rocker frame, (-a, d+R) and (a, d+R), m."""
    axle_height: float = 0.0
    """rocker: d, m."""
    total_mass: float = 0.0
    """rocker: body plus both sheaves, kg."""
    inertia: float = 0.0
    """rocker: inertia about the pivot, kg m^2."""
    pivot_damping: float = 0.0
    """rocker: rotational damper at the pivot, N m s/rad."""
    tree: battery.Tree | None = None
    """battery: the beams."""
    chord_slope: float = 0.0
    """h / L of the rope's chord (rope.right_height / rope.span), 1."""
    side: float = 1.0
    """+1: the rope rests on the sheaves (pushed up); -1: hold-down rollers push it down (support.side)."""
    sheave_radius: float = 0.0
    """R, m (the static solve's check that the rope lies under a hold-down roller)."""

    @property
    def sheaves(self) -> int:
        """Number of contact points."""
        if self.tree is not None:
            return self.tree.rollers
        return len(self.frame_points) if self.kind == "rocker" else len(self.sheave_x)

    @property
    def dofs(self) -> int:
        """Number of support coordinates (sprung heights, the rocker angle, the beam angles)."""
        if self.tree is not None:
            return self.tree.beams
        return {"sprung": self.sheaves, "rocker": 1}.get(self.kind, 0)

    @property
    def moving(self) -> bool:
        """The contact points turn with the support coordinates (rocker, battery): they slide along the rope."""
        return self.kind in ("rocker", "battery")


def tower(scenario: Scenario) -> Tower:
    """The tower of a scenario."""
    s = scenario.support
    common: dict[str, Any] = dict(
        kind=s.type,
        contact_stiffness=s.contact_stiffness,
        contact_damping=s.contact_damping,
        chord_slope=scenario.rope.chord_slope,
        side=s.side_sign,
        sheave_radius=s.sheave_radius,
    )
    if s.type in ("fixed", "sprung"):
        sprung = s.type == "sprung"
        stiffness = 0.0
        if sprung:
            assert s.spring_stiffness is not None, "a sprung support has a spring stiffness"
            stiffness = float(s.spring_stiffness)
        return Tower(
            **common,
            sheave_x=np.array(s.sheave_x, float),
            sheave_top=np.array(s.sheave_top, float),
            spring_stiffness=stiffness,
            sheave_mass=s.sheave_mass if sprung else 0.0,
        )
    if s.type == "battery" and len(s.level) > 1:
        return battery_tower(scenario)
    if s.type == "battery":
        s = one_level_rocker(s)
        common["kind"] = s.type
    if s.type == "rocker":
        a, d, r = s.half_spacing, s.axle_height, s.sheave_radius
        assert a is not None and d is not None and s.pivot is not None, "a rocker has its geometry"
        return Tower(
            **common,
            sheave_x=np.zeros(0),
            sheave_top=np.zeros(0),
            pivot=(s.pivot[0], s.pivot[1]),
            frame_points=np.array([[-a, d + s.side_sign * r], [a, d + s.side_sign * r]]),
            axle_height=d,
            total_mass=s.body_mass + 2 * s.sheave_mass,
            inertia=s.pivot_inertia,
            pivot_damping=s.pivot_damping,
        )
    return Tower(**common, sheave_x=np.zeros(0), sheave_top=np.zeros(0))


def one_level_rocker(s: Support) -> Support:
    """The rocker a one-level battery is: its beam the rocker body, its rollers the sheaves."""
    (level,) = s.level
    assert level.mass is not None and level.inertia is not None, "a valid level has its mass and inertia"
    return dataclasses.replace(
        s,
        type="rocker",
        half_spacing=level.half_spacing,
        axle_height=level.axle_height,
        body_mass=level.mass,
        body_inertia=level.inertia,
        pivot_damping=level.pivot_damping,
        level=(),
    )


def battery_tower(scenario: Scenario) -> Tower:
    """The tower of a battery support with its tree (any number of levels, also one)."""
    s = scenario.support
    return Tower(
        kind="battery",
        contact_stiffness=s.contact_stiffness,
        contact_damping=s.contact_damping,
        sheave_x=np.zeros(0),
        sheave_top=np.zeros(0),
        tree=battery.tree(s),
        chord_slope=scenario.rope.chord_slope,
        side=s.side_sign,
        sheave_radius=s.sheave_radius,
    )


def rocker_points(tw: Tower, phi: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World contact points of the rocker at angle phi: x (m), y (m)."""
    c, s = (math.cos(phi), math.sin(phi)) if np.ndim(phi) == 0 else (np.cos(phi), np.sin(phi))
    fx, fy = tw.frame_points[:, 0], tw.frame_points[:, 1]
    return tw.pivot[0] + c * fx - s * fy, tw.pivot[1] + s * fx + c * fy


def above_chord(tw: Tower, x, y):
    """Height above the chord y - (h/L) x of points (x, y), m (y itself on a level span)."""
    return y - tw.chord_slope * x


def contact_points(tw: Tower, z: np.ndarray, zd: np.ndarray) -> tuple[np.ndarray, ...]:
    """Contact points and their velocities (x, height above the chord, dx/dt, its rate), m and m/s.

    ``z``, ``zd``: the support coordinates and their rates (none for fixed).
    """
    x, y, xdot, ydot = _world_points(tw, z, zd)
    return x, above_chord(tw, x, y), xdot, above_chord(tw, xdot, ydot)


def _world_points(tw: Tower, z: np.ndarray, zd: np.ndarray) -> tuple[np.ndarray, ...]:
    """Contact points and their velocities in absolute heights (x, y, dx/dt, dy/dt), m and m/s."""
    if tw.tree is not None:
        return battery.contact_points(tw.tree, z, zd)
    if tw.kind == "rocker":
        # one state: scalars; a batch (nt, 1): broadcasts over the contacts
        phi, rate = (z[0], zd[0]) if z.ndim == 1 else (z[..., :1], zd[..., :1])
        x, y = rocker_points(tw, phi)
        # d/dt of the rotated point: rate * (-(y - y_p), x - x_p)
        return x, y, -rate * (y - tw.pivot[1]), rate * (x - tw.pivot[0])
    zero = np.zeros_like(tw.sheave_x)
    if tw.kind == "sprung":
        return tw.sheave_x, tw.sheave_top + z, zero, zd
    return tw.sheave_x, tw.sheave_top, zero, zero


def support_accelerations(
    tw: Tower, z: np.ndarray, x: np.ndarray, forces: np.ndarray, gravity: float, zd: np.ndarray | None = None
) -> np.ndarray:
    """Accelerations of the support coordinates (m/s^2 or rad/s^2); ``zd`` their rates (pivot damper)."""
    if tw.kind == "sprung":
        return (-tw.spring_stiffness * z - forces) / tw.sheave_mass
    if tw.tree is not None:
        return battery.accelerations(tw.tree, z, np.zeros_like(z) if zd is None else zd, forces, gravity)
    if tw.kind == "rocker":
        damper = tw.pivot_damping * zd[0] if zd is not None else 0.0
        return np.array([(rocker_moment(tw, z[0], x, forces, gravity) - damper) / tw.inertia])
    return np.zeros(0)


def rocker_moment(tw: Tower, phi: float, x: np.ndarray, forces: np.ndarray, gravity: float) -> float:
    """Moment about the pivot, N m (CCW +): rope pushing the sheaves down plus weight."""
    return float(-np.dot(x - tw.pivot[0], forces) + tw.total_mass * gravity * tw.axle_height * np.sin(phi))
