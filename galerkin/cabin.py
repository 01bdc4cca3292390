"""The cabin: kinematics and its three load models.

The cabin enters at ``position`` at t = 0, moves at ``speed`` and leaves the
rope at x = L (no force afterwards). With x_p(t) the cabin position and
w_p = w(x_p, t) the rope point under it, its force on the rope (down +) is

- "force": m g, a moving weight without inertia;
- "mass": m (g + d^2 w_p / dt^2), an inertial mass constrained to the rope
  point under it. From the Lagrangian of the mass on y = phi(x_p(t))^T T,
      d^2 w_p/dt^2 = phi^T T'' + 2 v phi'^T T' + v^2 phi''^T T,
  so the rope equations become (M + m phi phi^T) T'' = Q - m phi (g + 2 v
  phi'^T T' + v^2 phi''^T T): the consistent moving-mass matrix plus the
  Coriolis and centripetal (convective) terms (galerkin.system);
- "oscillator": a mass on a zero-rest-length spring k (seed F_f = -K_R (y_f -
  w)), m y_c'' = -m g + k (w_p - y_c), force on the rope k (w_p - y_c); at
  rest y_c = w_p - m g / k.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ropeway_spec.scenario import Scenario


@dataclass(frozen=True)
class Cabin:
    """Cabin data as the model uses it."""

    load: str
    """"none", "force", "mass" or "oscillator"."""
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

    @property
    def present(self) -> bool:
        """True when the scenario has a cabin."""
        return self.load != "none"

    @property
    def dofs(self) -> int:
        """Own coordinates: y_c for the oscillator, none otherwise."""
        return 1 if self.load == "oscillator" else 0

    @property
    def weight(self) -> float:
        """m g, N."""
        return self.mass * self.gravity

    @property
    def exit_time(self) -> float:
        """Time the cabin reaches x = L, s (inf if it never does, 0 if it starts there)."""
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


def cabin(scenario: Scenario) -> Cabin:
    """The cabin of a scenario."""
    c = scenario.cabin
    return Cabin(load=c.load, mass=c.mass, start=c.position, speed=c.speed, stiffness=c.suspension_stiffness,
                 gravity=scenario.simulation.gravity, span=scenario.rope.span)
