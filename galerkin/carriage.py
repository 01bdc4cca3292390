r"""The carriage: trolley on the rope, sprung bearing, swinging cabin, towed from a drive point.

Coordinates q = (x, y, u, beta): the trolley at (x, y), y held to the rope
point under it by the residual-flexibility tail (the rigid law of the "mass"
load, galerkin.cabin: R F = y - w_N), the bearing deflection u and the swing
angle beta. The derivation projects Newton-Euler with the Jacobian, as
cableway.ode does, on the level chord (x horizontal, y up)::

    r1 = (x, y)                                trolley m1
    r2 = (x, y - (r + u))                      bearing m2 (guide along the chord's normal)
    r3 = r2 + l (-sin beta, -cos beta)         cabin m3, inertia I3, turned by -beta

so beta > 0 puts the cabin behind the hinge (toward -x). With m = m1 + m2 +
m3, mb = m2 + m3, c = cos beta, s = sin beta::

    M = [[m,          0,       0,        -m3 l c    ],
         [0,          m,       -mb,       m3 l s    ],
         [0,          -mb,     mb,       -m3 l s    ],
         [-m3 l c,    m3 l s,  -m3 l s,   I3 + m3 l^2]]

convective terms k = m3 l beta'^2 (s, c, -c, 0), and the applied forces::

    Q_x    = cs (x_d(t) - x) + sigma F       towing spring, rope normal force
    Q_y    = -m g - F                        rope (F: the trolley row's force, up on the rope)
    Q_u    = mb g - cf u - d u'
    Q_beta = -m3 g l s - Dbeta beta'

M q'' + k = Q. The rope's normal force on the trolley is -F (-sigma, 1):
with the constraint y = w(x) its horizontal part is what Lagrange's equations
give, sigma being the mean of the rope's slopes on both sides of the trolley
(with the tail's part, galerkin.residual.slope). That sigma is d/dx of the
tail's energy, so rope + vehicle conserve energy exactly (tests).

Why the guide and the towing spring follow the chord, not the local slope:
a guide turned with w'(x) on a point trolley makes the rope carry the couple
of the guide's lateral force, and a string has no rotational stiffness at a
point (its modal compliance for a couple grows like N / (S L)): the series
would not converge. In this small-slope string model the local slope couples
through the normal force above; turning the guide by the slope (|w'| ~ 0.02
on the built-in scenarios) moves the hinge by (r + u) w' and shifts a share
|w'| of the internal forces between the bodies. The drive point x_d moves
along x; positions along the rope are measured in x (the arc length differs
by sqrt(1 + w'^2), 2e-4 at that slope).

Static equilibrium (drive at rest at x_d0 = cabin.position): F = -m g, u0 =
mb g / cf, beta0 = 0 and cs (x_d0 - x0) = sigma m g: the towing spring holds
the share of the weight along the slope, so the trolley sits at x0 = x_d0 -
sigma m g / cs (0.3 mm from x_d0 on the carriage scenario), found by a few
static solves (galerkin.model).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dgesv

from ropeway_spec.errors import SolverError
from ropeway_spec.scenario import Scenario


@dataclass(frozen=True)
class Carriage:
    """The vehicle's data, SI."""

    m1: float
    """Trolley mass, kg."""
    m2: float
    """Bearing mass, kg."""
    m3: float
    """Cabin mass, kg."""
    I3: float
    """Cabin inertia about its centre of mass, kg m^2."""
    l: float  # noqa: E741 (the source's name)
    """Hinge to the cabin's centre of mass, m."""
    r: float
    """Rope to the bearing at u = 0, m."""
    cf: float
    """Bearing spring, N/m."""
    d: float
    """Bearing damper, N s/m."""
    Dbeta: float
    """Swing damper, N m s/rad."""
    cs: float
    """Towing spring, N/m."""
    rest: float
    """Drive point at rest, x_d0, m."""
    speed: float
    """Drive speed, m/s."""
    ramp_time: float
    """Time to reach the speed, s (0: a step)."""
    g: float
    """Gravity, m/s^2."""

    @property
    def total_mass(self) -> float:
        """m1 + m2 + m3, kg."""
        return self.m1 + self.m2 + self.m3

    def drive(self, t: float | np.ndarray) -> np.ndarray:
        """x_d(t), m: at rest before t = 0, then the speed (reached over ramp_time for a ramp)."""
        time = np.maximum(np.asarray(t, float), 0.0)
        if self.ramp_time > 0:
            ramp = self.ramp_time
            return self.rest + np.where(time < ramp, self.speed * time**2 / (2 * ramp), self.speed * (time - ramp / 2))
        return self.rest + self.speed * time

    def _moved(self, t: float) -> float:
        """x_d(t) - x_d0 for t > 0, m (the right-hand side's scalar path of :meth:`drive`)."""
        ramp = self.ramp_time
        if t < ramp:
            return self.speed * t * t / (2 * ramp)
        return self.speed * (t - ramp / 2)

    def rest_deflection(self) -> float:
        """u0 = (m2 + m3) g / cf, m."""
        return (self.m2 + self.m3) * self.g / self.cf

    def mass_matrix(self, beta: float) -> np.ndarray:
        """M(beta) of q = (x, y, u, beta), SI."""
        m, mb, ml = self.total_mass, self.m2 + self.m3, self.m3 * self.l
        c, s = math.cos(beta), math.sin(beta)
        return np.array(
            [
                [m, 0.0, 0.0, -ml * c],
                [0.0, m, -mb, ml * s],
                [0.0, -mb, mb, -ml * s],
                [-ml * c, ml * s, -ml * s, self.I3 + ml * self.l],
            ]
        )

    def forces(self, t: float, q: np.ndarray, qd: np.ndarray, force: float, slope: float) -> np.ndarray:
        """Q - k at one state: ``force`` F up on the rope at the trolley, N; ``slope`` sigma there, 1."""
        x, _, u, beta = q
        ud, bd = qd[2], qd[3]
        drive = self.rest + self._moved(t) if t > 0 else self.rest
        c, s = math.cos(beta), math.sin(beta)
        centrifugal = self.m3 * self.l * bd**2
        mb = self.m2 + self.m3
        return np.array(
            [
                self.cs * (drive - x) + slope * force - centrifugal * s,
                -self.total_mass * self.g - force - centrifugal * c,
                mb * self.g - self.cf * u - self.d * ud + centrifugal * c,
                -self.m3 * self.g * self.l * s - self.Dbeta * bd,
            ]
        )

    def accelerations(self, t: float, q: np.ndarray, qd: np.ndarray, force: float, slope: float) -> np.ndarray:
        """q'' = M^-1 (Q - k), SI."""
        *_, qdd, info = dgesv(self.mass_matrix(q[3]), self.forces(t, q, qd, force, slope))  # LAPACK: a 4 x 4 system
        if info:
            raise SolverError("carriage: singular mass matrix")
        return qdd

    def energy(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Kinetic + gravity + spring energy with the drive at rest, J; q, qd of shape (..., 4)."""
        x, y, u, beta = np.moveaxis(np.asarray(q, float), -1, 0)
        qd = np.asarray(qd, float)
        kinetic = np.array([0.5 * v @ self.mass_matrix(b) @ v for b, v in zip(np.ravel(beta), qd.reshape(-1, 4))])
        bearing = y - self.r - u
        gravity = self.g * (self.m1 * y + self.m2 * bearing + self.m3 * (bearing - self.l * np.cos(beta)))
        springs = 0.5 * self.cf * u**2 + 0.5 * self.cs * (self.rest - x) ** 2
        return kinetic.reshape(np.shape(x)) + gravity + springs

    def cabin_acceleration(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """(x, y) acceleration of the cabin's centre of mass, m/s^2, shapes (..., 4) -> (..., 2)."""
        beta, bd = q[..., 3], qd[..., 3]
        c, s = np.cos(beta), np.sin(beta)
        ax = qdd[..., 0] - self.l * (c * qdd[..., 3] - s * bd**2)
        ay = qdd[..., 1] - qdd[..., 2] + self.l * (s * qdd[..., 3] + c * bd**2)
        return np.stack([ax, ay], axis=-1)


def carriage(scenario: Scenario) -> Carriage:
    """The vehicle of a scenario with cabin.load = "carriage"."""
    c = scenario.cabin
    return Carriage(
        m1=c.trolley_mass,
        m2=c.bearing_mass,
        m3=c.mass,
        I3=c.cabin_inertia,
        l=c.hanger_length,
        r=c.bearing_offset,
        cf=c.bearing_stiffness,
        d=c.bearing_damping,
        Dbeta=c.swing_damping,
        cs=c.towing_stiffness,
        rest=c.position,
        speed=c.speed,
        ramp_time=c.ramp_time if c.drive == "ramp" else 0.0,
        g=scenario.simulation.gravity,
    )
