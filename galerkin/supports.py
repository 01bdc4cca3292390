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

Several towers (``[[support]]``): :class:`Towers` holds one Tower per tower,
left to right; its contact points, laws and coordinates are the towers'
concatenated in that order (sheaves left to right over all towers, the
coordinates tower by tower), and every function here takes it as well as a
single Tower. The model's system holds a Towers always (one part for one tower).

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
from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import TURNING_TYPES, Scenario, Support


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
    reference: tuple[np.ndarray, np.ndarray] | None = None
    """(x, y) knots of the piecewise straight line heights are measured from with a stepped tension
    (galerkin.modes.ModalBasis.reference_knots), m; None: the chord."""
    side: float = 1.0
    """+1: the rope rests on the sheaves (pushed up); -1: hold-down rollers push it down (support.side)."""
    sheave_radius: float = 0.0
    """R, m (the static solve's check that the rope lies under a hold-down roller)."""
    key: str = "support"
    """The tower's key in messages: ``support``, or ``support[i]`` among several towers."""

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
        return self.kind in TURNING_TYPES


@dataclass(frozen=True, eq=False)
class Towers:
    """Every tower of a scenario, left to right: the parts' sheaves and coordinates concatenated in order.

    The per-sheave arrays are the parts' values repeated over their sheaves (shape (sheaves,)).
    """

    parts: tuple[Tower, ...]
    """One Tower per tower, left to right."""
    signs: np.ndarray
    """Side of each sheave: +1 under the rope, -1 a hold-down roller over it."""
    stiffness: np.ndarray
    """Contact stiffness k_c of each sheave, N/m."""
    damping: np.ndarray
    """Contact damping c_c of each sheave, N s/m."""
    radius: np.ndarray
    """Radius R of each sheave, m."""

    @property
    def sheaves(self) -> int:
        """Number of contact points over all towers."""
        return sum(p.sheaves for p in self.parts)

    @property
    def dofs(self) -> int:
        """Number of support coordinates over all towers."""
        return sum(p.dofs for p in self.parts)

    @property
    def moving(self) -> bool:
        """Some contact points turn with the support coordinates (a rocker or a battery)."""
        return any(p.moving for p in self.parts)

    @property
    def hold_down(self) -> bool:
        """Some tower has hold-down rollers (support.side = "below")."""
        return bool((self.signs < 0).any())

    @property
    def damped(self) -> bool:
        """Some contact is damped."""
        return bool(self.damping.any())

    @property
    def chord_slope(self) -> float:
        """h / L of the rope's chord, 1."""
        return self.parts[0].chord_slope

    def referenced(self, knots: tuple[np.ndarray, np.ndarray]) -> Towers:
        """The same towers with heights measured from the line through ``knots`` (Tower.reference)."""
        return dataclasses.replace(self, parts=tuple(dataclasses.replace(p, reference=knots) for p in self.parts))

    @property
    def only(self) -> Tower:
        """The one tower (the modal integrator carries one); ScenarioError naming galerkin.solver otherwise."""
        if len(self.parts) != 1:
            raise ScenarioError(
                f"galerkin.solver: the modal integrator carries one tower, the scenario has {len(self.parts)}; "
                "several towers need a solve_ivp method (e.g. DOP853, LSODA)"
            )
        return self.parts[0]

    def slices(self) -> list[tuple[Tower, slice, slice]]:
        """(tower, its sheaves, its coordinates) of every part, left to right."""
        out, c, z = [], 0, 0
        for p in self.parts:
            out.append((p, slice(c, c + p.sheaves), slice(z, z + p.dofs)))
            c, z = c + p.sheaves, z + p.dofs
        return out

    def beam_index(self) -> np.ndarray:
        """Indices into the support coordinates of every beam angle, in ``beam_angles`` order."""
        return np.array([i for p, _, z in self.slices() if p.moving for i in range(z.start, z.stop)], dtype=int)

    def sprung(self) -> list[tuple[int, int, Tower]]:
        """(sheave index, coordinate index, tower) of every sprung sheave."""
        return [
            (c.start + i, z.start + i, p) for p, c, z in self.slices() if p.kind == "sprung" for i in range(p.sheaves)
        ]


def combine(parts: tuple[Tower, ...]) -> Towers:
    """The Towers of these parts (left to right)."""

    def each(value) -> np.ndarray:
        return np.concatenate([np.full(p.sheaves, value(p), dtype=float) for p in parts])

    return Towers(
        parts=parts,
        signs=each(lambda p: p.side),
        stiffness=each(lambda p: p.contact_stiffness),
        damping=each(lambda p: p.contact_damping),
        radius=each(lambda p: p.sheave_radius),
    )


def towers(scenario: Scenario) -> Towers:
    """Every tower of a scenario, left to right."""
    return combine(tuple(tower(scenario, s, scenario.tower_key(i)) for i, s in enumerate(scenario.towers)))


def tower(scenario: Scenario, s: Support | None = None, key: str = "support") -> Tower:
    """The tower ``s`` of a scenario (default: its one tower), named ``key`` in messages."""
    s = scenario.support if s is None else s
    common: dict[str, Any] = dict(
        kind=s.type,
        contact_stiffness=s.contact_stiffness,
        contact_damping=s.contact_damping,
        chord_slope=scenario.rope.chord_slope,
        side=s.side_sign,
        sheave_radius=s.sheave_radius,
        key=key,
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
        return battery_tower(scenario, s, key)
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


def battery_tower(scenario: Scenario, s: Support | None = None, key: str = "support") -> Tower:
    """The tower of a battery support with its tree (any number of levels, also one); default: the one tower."""
    s = scenario.support if s is None else s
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
        key=key,
    )


def rocker_points(tw: Tower, phi: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World contact points of the rocker at angle phi: x (m), y (m)."""
    c, s = (math.cos(phi), math.sin(phi)) if np.ndim(phi) == 0 else (np.cos(phi), np.sin(phi))
    fx, fy = tw.frame_points[:, 0], tw.frame_points[:, 1]
    return tw.pivot[0] + c * fx - s * fy, tw.pivot[1] + s * fx + c * fy


def above_chord(tw: Tower | Towers, x, y):
    """Height above the chord y - (h/L) x of points (x, y), m (y itself on a level span; above the
    Tower.reference line with a stepped tension)."""
    reference = tw.reference if isinstance(tw, Tower) else tw.parts[0].reference
    if reference is None:
        return y - tw.chord_slope * x
    return y - np.interp(x, *reference)


def _rate_above_chord(tw: Tower, x, xdot, ydot):
    """d/dt of :func:`above_chord` at points x moving at (xdot, ydot), m/s."""
    if tw.reference is None:
        return above_chord(tw, xdot, ydot)
    kx, ky = tw.reference
    slope = np.diff(ky) / np.diff(kx)
    return ydot - slope[np.clip(np.searchsorted(kx, x, side="right") - 1, 0, len(slope) - 1)] * xdot


def contact_points(tw: Tower | Towers, z: np.ndarray, zd: np.ndarray) -> tuple[np.ndarray, ...]:
    """Contact points and their velocities (x, height above the chord, dx/dt, its rate), m and m/s.

    ``z``, ``zd``: the support coordinates and their rates (none for fixed), shape (..., dofs);
    several towers: each tower's, concatenated left to right (shape (..., sheaves)).
    """
    if isinstance(tw, Towers):
        if len(tw.parts) == 1:
            return contact_points(tw.parts[0], z, zd)
        lead = z.shape[:-1]
        each = [
            [np.broadcast_to(a, (*lead, p.sheaves)) for a in contact_points(p, z[..., dz], zd[..., dz])]
            for p, _, dz in tw.slices()
        ]
        return tuple(np.concatenate([part[k] for part in each], axis=-1) for k in range(4))
    x, y, xdot, ydot = _world_points(tw, z, zd)
    return x, above_chord(tw, x, y), xdot, _rate_above_chord(tw, x, xdot, ydot)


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
    tw: Tower | Towers,
    z: np.ndarray,
    x: np.ndarray,
    forces: np.ndarray,
    gravity: float,
    zd: np.ndarray | None = None,
    slopes: np.ndarray | None = None,
) -> np.ndarray:
    """Accelerations of the support coordinates (m/s^2 or rad/s^2); ``zd`` their rates (pivot damper).

    ``x``, ``forces``: the contact points (m) and forces up on the rope (N) of every sheave; ``slopes``:
    the rope's absolute slope at each (the "normal" push on the beams), None for the vertical push."""
    if isinstance(tw, Towers):
        if len(tw.parts) == 1:
            return support_accelerations(tw.parts[0], z, x, forces, gravity, zd, slopes)
        return np.concatenate(
            [
                support_accelerations(
                    p,
                    z[dz],
                    x[c],
                    forces[c],
                    gravity,
                    None if zd is None else zd[dz],
                    None if slopes is None else slopes[c],
                )
                for p, c, dz in tw.slices()
            ]
        )
    if tw.kind == "sprung":
        return (-tw.spring_stiffness * z - forces) / tw.sheave_mass
    if tw.tree is not None:
        return battery.accelerations(tw.tree, z, np.zeros_like(z) if zd is None else zd, forces, gravity, slopes)
    if tw.kind == "rocker":
        damper = tw.pivot_damping * zd[0] if zd is not None else 0.0
        return np.array([(rocker_moment(tw, z[0], x, forces, gravity, slopes) - damper) / tw.inertia])
    return np.zeros(0)


def rocker_levers(tw: Tower, phi: float, x: np.ndarray, slopes: np.ndarray | None = None) -> np.ndarray:
    """Moment about the pivot per unit force up on the rope at each sheave, m: -(x - x_p), and with the
    rope's slopes t (the "normal" push F (t, -1) on the sheave) also -(y - y_p) t."""
    levers = -(np.asarray(x) - tw.pivot[0])
    if slopes is not None:
        levers = levers - (rocker_points(tw, phi)[1] - tw.pivot[1]) * np.asarray(slopes)
    return levers


def rocker_moment(
    tw: Tower, phi: float, x: np.ndarray, forces: np.ndarray, gravity: float, slopes: np.ndarray | None = None
) -> float:
    """Moment about the pivot, N m (CCW +): rope pushing the sheaves (vertically, or normal to the rope of
    slopes ``slopes``) plus weight."""
    rope = float(np.dot(rocker_levers(tw, phi, x, slopes), forces))
    return rope + float(tw.total_mass * gravity * tw.axle_height * np.sin(phi))
