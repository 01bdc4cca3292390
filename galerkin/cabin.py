"""The cabin: kinematics and its load models.

The cabin enters at ``position`` at t = 0, moves at ``speed`` and leaves the
rope at x = L (no force afterwards). Several cabins (``Scenario.cabins``) are
each a Cabin of their own: their point forces follow the sheaves' in cabin
order, their own coordinates the towers' (galerkin.system). With x_p(t) the cabin position and
w_p = w(x_p, t) the rope point under it, its force on the rope (down +) is

- "force": m g, a moving weight without inertia;
- "mass": m (g + d^2 w_p / dt^2), an inertial mass constrained to the rope
  point under it. From the Lagrangian of the mass on y = phi(x_p(t))^T T,
      d^2 w_p/dt^2 = phi^T T'' + 2 v phi'^T T' + v^2 phi''^T T,
  so the rope equations become (M + m phi phi^T) T'' = Q - m phi (g + 2 v
  phi'^T T' + v^2 phi''^T T): the consistent moving-mass matrix plus the
  Coriolis and centripetal (convective) terms (galerkin.system). That is the
  plain series (``tail`` off). With the residual flexibility on (``tail``),
  the modes beyond N stay in the model as a quasi-static spring of
  compliance R(x_p, x_p) (galerkin.residual) between the series point and
  the mass, which gets its own coordinate y_c: m y_c'' = -m g + F with F =
  (phi^T T + sum_j R_pj F_j - y_c) / R_pp down on the rope, i.e. the
  "oscillator" law with the spring replaced by the tail alone;
- "carriage": the cable-way vehicle (galerkin.carriage), its trolley's two
  wheels each held to the rope by the same tail law; its x, wheel heights,
  bearing deflection and swing angle are its own coordinates, towed from a
  drive point (it never leaves);
- "oscillator": a mass on a zero-rest-length spring k (seed F_f = -K_R (y_f -
  w)), m y_c'' = -m g + k (w_p - y_c), force on the rope k (w_p - y_c); at
  rest y_c = w_p - m g / k.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from galerkin.carriage import Carriage, carriage
from ropeway_spec.scenario import Scenario


@dataclass(frozen=True)
class Cabin:
    """Cabin data as the model uses it."""

    load: str
    """"none", "force", "mass", "oscillator" or "carriage"."""
    mass: float
    """m, kg."""
    start: float
    """Position at t = 0 (and the static position), m."""
    speed: float
    """v, m/s."""
    stiffness: float
    """oscillator: suspension stiffness k, N/m."""
    gravity: float
    """g, m/s^2."""
    span: float
    """L, m (where the cabin leaves)."""
    tail: bool = False
    """"mass": the truncated modes as a spring to the mass's own coordinate (see the module)."""
    vehicle: Carriage | None = None
    """"carriage": the vehicle (start: the trolley's static x)."""
    shares: tuple[float, float] = (0.5, 0.5)
    """"carriage": the rear and front wheels' static shares of the weight (galerkin.static.equilibrium)."""

    @property
    def present(self) -> bool:
        """True when the scenario has a cabin."""
        return self.load != "none"

    @property
    def sprung(self) -> bool:
        """True when the cabin has its own coordinate y_c on a spring (oscillator, mass with tail)."""
        return self.load == "oscillator" or (self.load == "mass" and self.tail)

    @property
    def point(self) -> bool:
        """True when the cabin is a point force of galerkin.points (all but the plain-series mass)."""
        return self.load in ("force", "carriage") or self.sprung

    @property
    def dofs(self) -> int:
        """Own coordinates: y_c when sprung, the carriage's (x, y1, y2, u, beta), none otherwise."""
        if self.vehicle is not None:
            return 5
        return 1 if self.sprung else 0

    @property
    def rows(self) -> int:
        """Point forces of the cabin on the rope while on it: the carriage's two wheels, else one."""
        return 2 if self.vehicle is not None else 1

    @property
    def weight(self) -> float:
        """m g, N (the carriage: all three bodies)."""
        if self.vehicle is not None:
            return self.vehicle.total_mass * self.gravity
        return self.mass * self.gravity

    @property
    def exit_time(self) -> float:
        """Time the cabin reaches x = L, s (inf if it never does, 0 if it starts there; the carriage: inf)."""
        if self.vehicle is not None:
            return math.inf
        if not self.present or self.start >= self.span:
            return 0.0
        return (self.span - self.start) / self.speed if self.speed > 0 else math.inf

    def position(self, t: float) -> float:
        """x_p(t), m (stays at L once the cabin has left)."""
        return min(self.start + self.speed * t, self.span)

    def on_rope(self, t: float) -> bool:
        """True while the cabin loads the rope."""
        return t < self.exit_time

    @property
    def rest_offset(self) -> float:
        """oscillator: static spring elongation m g / k, m (0 for other loads)."""
        return self.weight / self.stiffness if self.load == "oscillator" else 0.0


def cabins(scenario: Scenario) -> tuple[Cabin, ...]:
    """Every cabin of a scenario, in cabin order (``Scenario.cabins``; one for a single cabin)."""
    return tuple(
        Cabin(
            load=c.load,
            mass=c.mass,
            start=c.position,
            speed=speed,
            stiffness=c.suspension_stiffness,
            gravity=scenario.simulation.gravity,
            span=scenario.rope.span,
            tail=c.load == "mass" and scenario.galerkin.residual_flexibility,
            vehicle=carriage(scenario) if c.load == "carriage" else None,
        )
        for c, speed in zip(scenario.cabins, scenario.horizontal_speeds)
    )
