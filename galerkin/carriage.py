r"""The carriage: a two-wheel trolley on the rope, sprung bearing, swinging cabin, towed from a drive point.

Coordinates q = (x, y1, y2, u, beta): the trolley's centre x, the heights y1,
y2 of its wheels at x -+ b/2 (wheelbase b) above the rope's chord (slope s =
h / L, as the modes; the trolley's height is (y1 + y2) / 2 + s x), each held to the rope point under
it by the residual-flexibility tail (the rigid law of the "mass" load,
galerkin.cabin: R F_k = y_k - w_N(x_k)), the bearing deflection u and the
cabin's swing angle beta (absolute, > 0 behind the hinge, toward -x). The
trolley's axis is the chord between the wheel points, at theta = atan((y2 -
y1) / b + s), with the tangent t = (cos theta, sin theta) and the normal below it
n = (sin theta, -cos theta)::

    r1 = (x, (y1 + y2) / 2 + s x)              trolley m1 (turns with theta)
    r2 = r1 + (r + u) n                        bearing m2 (guide along the axis's normal, turns with theta)
    r3 = r2 + l (-sin beta, -cos beta)         cabin m3, inertia I3, turned by -beta

The equations come by projection (TMT): with the Jacobians J_i = dr_i/dq and
the convective accelerations gamma_i (r_i'' = J_i q'' + gamma_i),

    M = sum m_i J_i^T J_i + I_lock J_th^T J_th + I3 e_beta e_beta^T,
    Q = sum J_i^T (f_i - m_i gamma_i) - I_lock J_th^T gamma_th + (springs, dampers, rope),

J_th = dtheta/dq. The applied forces: gravity on each body; the bearing
spring-damper along the guide (-cf u - d u' on u); the swing damper Dbeta in
the hinge on the rotation relative to the bearing (beta' + theta'); the
towing force cs (x_d(t) - x) along t at r1; each wheel's rope force -F_k
(-sigma_k, 1), F_k up on the rope, sigma_k the mean of the rope's slopes at
x_k (with the tail's part, galerkin.residual.slope): Lagrange's equations of
y_k = w(x_k) give that horizontal part, and it is d/dx of the tail's energy.
These are the multibody model's bodies and joints (mbs_ropeway.carriage):
the same axis, guide, hinge damper and pull along the tangent, and I_lock its
rotary inertia of trolley and bearing. The wheels sit at x -+ b/2 along x
(the rigid trolley's b cos theta differs by b theta^2 / 2, 5e-5 m at the
built-in slopes). Distances along the rope are taken along the chord: dx
sqrt(1 + s^2) (the drive point moves at dx/dt = cabin.speed / sqrt(1 + s^2);
the towing spring's stretch, the excursion).

Why two wheels: a guide that turns with the slope at a single point makes
the rope carry the couple of the guide's lateral force, and a string has no
rotational stiffness at a point (its modal compliance for a couple grows
like N / (S L)): the series would not converge. Over a wheelbase the couple
is two vertical forces, which the string carries. Wheelbase 0 is refused
(cabin.trolley_wheelbase, galerkin.settings).

The pull keeps the tangent's direction while its magnitude measures x, so it
is no potential force: its power beyond the spring's potential is
:meth:`Carriage.tow_excess_power` (the energy tests add its work).

Static equilibrium (drive at rest at x_d0 = cabin.position, q' = 0): beta0 =
0 (only gravity and the hinge act on the cabin), u0 = (m2 + m3) g cos theta
/ cf, and the x, y1, y2 rows are linear in the towing force and the wheel
forces F_1, F_2 (:meth:`Carriage.static_loads`), found with the rope's
shape by a few static solves (galerkin.static.equilibrium).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dgesv

from ropeway_spec.errors import SolverError
from ropeway_spec.scenario import Scenario

#: Rotary inertia of trolley and bearing together, kg m^2: they turn with the
#: axis only (a few hundredths of a radian); the multibody model's stand-in for
#: point masses (0.01 each), small against the cabin's I3, and it keeps M regular at r + u = 0.
LOCKED_INERTIA = 2.0e-2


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
    wheelbase: float = 0.5
    """b, m: the wheels at x -+ b/2."""
    chord_slope: float = 0.0
    """s = h / L of the rope's chord, 1: the wheel heights y1, y2 are above the chord (as the modes)."""

    @property
    def stretch(self) -> float:
        """Rope length per horizontal metre along the chord, sqrt(1 + s^2), 1: distances along the rope are dx times it."""
        return math.hypot(1.0, self.chord_slope)

    def axis_angle(self, y1: float, y2: float) -> float:
        """theta of the wheels' chord with the wheel heights y1, y2 above the rope's chord, rad."""
        return math.atan2(y2 - y1 + self.chord_slope * self.wheelbase, self.wheelbase)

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

    def rest_deflection(self, theta: float = 0.0) -> float:
        """u0 = (m2 + m3) g cos theta / cf at the axis angle theta (rad), m."""
        return (self.m2 + self.m3) * self.g * math.cos(theta) / self.cf

    def _axis(self, q: np.ndarray, qd: np.ndarray) -> tuple[float, np.ndarray, float, float]:
        """theta (rad), J_th (1/m), theta' (rad/s) and the convective gamma_th (rad/s^2) of the wheels' chord."""
        b, dd = self.wheelbase, qd[2] - qd[1]
        d = q[2] - q[1] + self.chord_slope * b  # the absolute rise over the wheelbase
        h = b * b + d * d
        slope = b / h  # dtheta/dd
        jac = np.array([0.0, -slope, slope, 0.0, 0.0])
        return math.atan2(d, b), jac, slope * dd, -2.0 * b * d / h**2 * dd * dd

    def _bodies(self, q: np.ndarray, qd: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray], tuple]:
        """Jacobians J_1..3 (2 x 5) and convective accelerations gamma_1..3 (m/s^2), the axis data."""
        theta, jth, thd, gth = axis = self._axis(q, qd)
        t = np.array([math.cos(theta), math.sin(theta)])
        n = np.array([t[1], -t[0]])
        rho, ud, bd = self.r + q[3], qd[3], qd[4]
        cb, sb = math.cos(q[4]), math.sin(q[4])
        j1 = np.array([[1.0, 0.0, 0.0, 0.0, 0.0], [self.chord_slope, 0.5, 0.5, 0.0, 0.0]])
        j2 = j1 + np.outer(t, rho * jth)
        j2[:, 3] += n
        j3 = j2.copy()
        j3[:, 4] += self.l * np.array([-cb, sb])
        # r2'' = r1'' + u'' n + rho theta'' t + 2 u' theta' t - rho theta'^2 n
        g2 = (rho * gth + 2.0 * ud * thd) * t - rho * thd * thd * n
        g3 = g2 + self.l * bd * bd * np.array([sb, cb])
        return [j1, j2, j3], [np.zeros(2), g2, g3], axis

    def _masses(self) -> tuple[float, float, float]:
        """m1, m2, m3 in the order of :meth:`_bodies`, kg."""
        return self.m1, self.m2, self.m3

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) of q = (x, y1, y2, u, beta), SI."""
        return self._mass(self._bodies(q, np.zeros(5)))

    def _mass(self, bodies) -> np.ndarray:
        """M from the Jacobians of :meth:`_bodies`, SI."""
        jacs, _, (_, jth, _, _) = bodies
        M = sum(m * j.T @ j for m, j in zip(self._masses(), jacs)) + LOCKED_INERTIA * np.outer(jth, jth)
        M[4, 4] += self.I3
        return M

    def towing_force(self, t: float, x: float) -> float:
        """cs (x_d(t) - x) sqrt(1 + s^2), N: the spring's stretch measured along the rope, the force along the trolley's axis."""
        return self.cs * self.stretch * ((self.rest + self._moved(t) if t > 0 else self.rest) - x)

    def forces(self, t: float, q: np.ndarray, qd: np.ndarray, force: np.ndarray, slope: np.ndarray) -> np.ndarray:
        """Q - convective terms at one state: ``force`` F_k up on the rope at the wheels, N; ``slope`` sigma_k, 1."""
        return self._applied(q, qd, self.towing_force(t, q[0]), force, slope)

    def _applied(self, q, qd, tow: float, force, slope, bodies=None) -> np.ndarray:
        """The generalized forces with the towing force ``tow`` (N) along the axis (``bodies``: :meth:`_bodies`)."""
        jacs, gammas, (theta, jth, thd, gth) = self._bodies(q, qd) if bodies is None else bodies
        Q = np.zeros(5)
        for m, j, gamma in zip(self._masses(), jacs, gammas):
            Q += j.T @ (np.array([0.0, -m * self.g]) - m * gamma)
        Q -= LOCKED_INERTIA * gth * jth
        Q[3] -= self.cf * q[3] + self.d * qd[3]
        Q -= self.Dbeta * (qd[4] + thd) * (np.eye(5)[4] + jth)  # the hinge damper: rate relative to the bearing
        Q += tow * (jacs[0].T @ np.array([math.cos(theta), math.sin(theta)]))
        Q[0] += float(np.dot(slope, force))
        Q[1:3] -= force
        return Q

    def accelerations(self, t: float, q: np.ndarray, qd: np.ndarray, force, slope) -> np.ndarray:
        """q'' = M^-1 (Q - convective terms), SI."""
        bodies = self._bodies(q, qd)  # M depends on q only: the same Jacobians
        rhs = self._applied(q, qd, self.towing_force(t, q[0]), force, slope, bodies)
        *_, qdd, info = dgesv(self._mass(bodies), rhs)  # LAPACK: a 5 x 5 system
        if info:
            raise SolverError("carriage: singular mass matrix")
        return qdd

    def static_loads(self, y1: float, y2: float, slope: np.ndarray) -> tuple[float, np.ndarray, float]:
        """At rest with the wheels at heights y1, y2 on rope slopes sigma_k: (x_d0 - x0 (m), F_k up on the rope (N), u0 (m)).

        beta0 = 0, u0 from the guide's row; the x, y1, y2 rows are linear in
        the towing force s and F_1, F_2: three evaluations of Q give them.
        """
        theta = self.axis_angle(y1, y2)
        q = np.array([0.0, y1, y2, self.rest_deflection(theta), 0.0])
        rest = np.zeros(5)

        def rows(tow: float, force: np.ndarray) -> np.ndarray:
            return self._applied(q, rest, tow, force, slope)[:3]

        base = rows(0.0, np.zeros(2))
        A = np.column_stack([rows(1.0, np.zeros(2)) - base, *(rows(0.0, e) - base for e in np.eye(2))])
        tow, f1, f2 = np.linalg.solve(A, -base)
        return tow / (self.cs * self.stretch), np.array([f1, f2]), float(q[3])

    def tow_excess_power(self, t: float, q: np.ndarray, qd: np.ndarray) -> float:
        """Power of the pull along the axis beyond the towing spring's potential, W (the spring's own is
        -cs (1 + s^2) (x_d - x) x')."""
        theta, s = self.axis_angle(q[1], q[2]), self.chord_slope
        tow = self.towing_force(t, q[0])
        along_x = math.cos(theta) + s * math.sin(theta) - self.stretch  # the pull's x rate less the spring's
        return tow * (along_x * qd[0] + math.sin(theta) * 0.5 * (qd[1] + qd[2]))

    def energy(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Kinetic + gravity + spring energy with the drive at rest, J; q, qd of shape (..., 5)."""
        q, qd = np.asarray(q, float), np.asarray(qd, float)
        flat_q, flat_v = q.reshape(-1, 5), qd.reshape(-1, 5)
        kinetic = np.array([0.5 * v @ self.mass_matrix(c) @ v for c, v in zip(flat_q, flat_v)])
        x, y1, y2, u, beta = flat_q.T
        theta = np.arctan2(y2 - y1 + self.chord_slope * self.wheelbase, self.wheelbase)
        trolley = 0.5 * (y1 + y2) + self.chord_slope * x
        bearing = trolley - (self.r + u) * np.cos(theta)
        gravity = self.g * (self.m1 * trolley + self.m2 * bearing + self.m3 * (bearing - self.l * np.cos(beta)))
        springs = 0.5 * self.cf * u**2 + 0.5 * self.cs * (self.stretch * (self.rest - x)) ** 2
        return (kinetic + gravity + springs).reshape(q.shape[:-1])

    def cabin_acceleration(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """(x, y) acceleration of the cabin's centre of mass, m/s^2, shapes (..., 5) -> (..., 2)."""
        flat = [np.asarray(a, float).reshape(-1, 5) for a in (q, qd, qdd)]
        out = []
        for qi, vi, ai in zip(*flat):
            jacs, gammas, _ = self._bodies(qi, vi)
            out.append(jacs[2] @ ai + gammas[2])
        return np.array(out).reshape(*np.shape(q)[:-1], 2)

    def wheels(self, x):
        """x of the rear and front wheel, m, shape (..., 2)."""
        half = 0.5 * self.wheelbase
        return np.stack([np.asarray(x, float) - half, np.asarray(x, float) + half], axis=-1)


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
        speed=scenario.horizontal_speed,
        ramp_time=c.ramp_time if c.drive == "ramp" else 0.0,
        g=scenario.simulation.gravity,
        wheelbase=c.trolley_wheelbase,
        chord_slope=scenario.rope.chord_slope,
    )
