"""The assembled equations of motion: rope modes, support and cabin coordinates.

State layout (first order): y = [T (N), z (nz), T' (N), z' (nz)] with the
modal amplitudes T (m) and the coordinates z = [sprung sheave heights (m) or
the rocker angle (rad)], followed by the oscillator cabin's y_c (m).

Rope:     M T'' + C T' + K T = E_g + sum_i phi(x_i) F_i - phi(x_p) F_c
Sheaves:  see galerkin.supports;  cabin: see galerkin.cabin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from galerkin.cabin import Cabin, cabin
from galerkin.modes import ModalBasis, basis
from galerkin.supports import Tower, contact_force, contact_points, support_accelerations, tower
from validation.scenario import Scenario


@dataclass(frozen=True, eq=False)
class RopeSystem:
    """Everything the right-hand side needs, built once per scenario."""

    modes: ModalBasis
    tower: Tower
    cabin: Cabin
    gravity: float
    """g, m/s^2."""

    @property
    def n(self) -> int:
        """Number of modes N."""
        return len(self.modes.k)

    @property
    def nz(self) -> int:
        """Number of support and cabin coordinates."""
        return self.tower.dofs + self.cabin.dofs

    def split(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(T, z, T', z') views of a state vector (or of the last axis of an array)."""
        n, m = self.n, self.n + self.nz
        return y[..., :n], y[..., n:m], y[..., m:m + n], y[..., m + n:]

    def contacts(self, T: np.ndarray, z: np.ndarray, V: np.ndarray, zd: np.ndarray) -> tuple[np.ndarray, ...]:
        """Contact x (m), heights (m), mode shapes there, forces (N) at one state."""
        nt = self.tower.dofs
        x, y, xdot, ydot = contact_points(self.tower, z[:nt], zd[:nt])
        phi = self.modes.shapes(x)
        w_rate = phi @ V
        if self.tower.kind == "rocker":  # the contact point slides along the rope
            w_rate = w_rate + (self.modes.slopes(x) @ T) * xdot
        return x, y, phi, contact_force(self.tower, y - phi @ T, ydot - w_rate)

    def rhs(self, on_rope: bool):
        """f(t, y) of one segment: with the cabin on the rope or after it left."""
        modes, cab, g = self.modes, self.cabin, self.gravity
        nt = self.tower.dofs
        load = cab.load if on_rope else "none"

        def f(t: float, y: np.ndarray) -> np.ndarray:
            T, z, V, zd = self.split(y)
            x, _, phi, forces = self.contacts(T, z, V, zd)
            q = modes.gravity_load - modes.stiffness * T - modes.damping * V + forces @ phi
            z_acc = np.zeros(self.nz)
            z_acc[:nt] = support_accelerations(self.tower, z[:nt], x, forces, g)
            if load == "none":
                return np.concatenate([V, zd, q / modes.mass, z_acc])
            xp = cab.position(t)
            phip = modes.shapes(xp)
            if load == "force":
                q -= cab.weight * phip
            elif load == "oscillator":
                spring = cab.stiffness * (phip @ T - z[nt])
                q -= spring * phip
                z_acc[nt] = spring / cab.mass - g
            else:
                return np.concatenate([V, zd, self._mass_acceleration(q, xp, phip, T, V), z_acc])
            return np.concatenate([V, zd, q / modes.mass, z_acc])

        def frozen(t: float, y: np.ndarray) -> np.ndarray:
            out = f(t, y)
            if cab.load == "oscillator":  # the cabin has left: its coordinate stays put
                out[self.n + nt] = out[-1] = 0.0
            return out

        return frozen if (cab.load == "oscillator" and not on_rope) else f

    def _mass_acceleration(self, q, xp, phip, T, V) -> np.ndarray:
        """T'' of the moving-mass model by Sherman-Morrison on M + m phi phi^T."""
        modes, cab = self.modes, self.cabin
        v = cab.speed
        convective = 2 * v * (modes.slopes(xp) @ V) + v**2 * (modes.curvatures(xp) @ T)
        q = q - cab.mass * (self.gravity + convective) * phip
        u = phip / modes.mass
        return q / modes.mass - u * (cab.mass * (u @ q) / (1.0 + cab.mass * (u @ phip)))

    def jacobian(self, on_rope: bool):
        """J(t, y) = df/dy: the modal columns analytically, the few z columns by differences."""
        f = self.rhs(on_rope)
        n, nz = self.n, self.nz
        size = 2 * (n + nz)

        def jac(t: float, y: np.ndarray) -> np.ndarray:
            J = np.zeros((size, size))
            J[:n + nz, n + nz:] = np.eye(n + nz)
            self._modal_columns(J, t, y, on_rope)
            f0 = f(t, y)
            for col in [*range(n, n + nz), *range(2 * n + nz, size)]:
                step = 1e-7 * max(1.0, abs(y[col]))
                shifted = y.copy()
                shifted[col] += step
                J[:, col] = (f(t, shifted) - f0) / step
            return J

        return jac

    def _modal_columns(self, J: np.ndarray, t: float, y: np.ndarray, on_rope: bool) -> None:
        """Fill d(accelerations)/d(T, T') for the rope and coordinate rows."""
        modes, n, nz, nt = self.modes, self.n, self.nz, self.tower.dofs
        T, z, V, zd = self.split(y)
        x, _, phi, forces = self.contacts(T, z, V, zd)
        active = forces > 0
        k, c = self.tower.contact_stiffness, self.tower.contact_damping
        dF_dT = -k * phi * active[:, None]
        dF_dV = -c * phi * active[:, None]
        if self.tower.kind == "rocker":
            _, _, xdot, _ = contact_points(self.tower, z[:nt], zd[:nt])
            dF_dT = dF_dT - c * (xdot * active)[:, None] * modes.slopes(x)
        dQ_dT = np.diag(-modes.stiffness) + phi.T @ dF_dT
        dQ_dV = np.diag(-modes.damping) + phi.T @ dF_dV
        rows = slice(n + nz, 2 * n + nz)  # rope acceleration rows
        zrows = 2 * n + nz
        if self.tower.kind == "sprung":
            J[zrows:zrows + nt, :n] = -dF_dT / self.tower.sheave_mass
            J[zrows:zrows + nt, n + nz:2 * n + nz] = -dF_dV / self.tower.sheave_mass
        elif self.tower.kind == "rocker":
            lever = (x - self.tower.pivot[0]) / self.tower.inertia
            J[zrows, :n] = -lever @ dF_dT
            J[zrows, n + nz:2 * n + nz] = -lever @ dF_dV
        load = self.cabin.load if on_rope else "none"
        phip = modes.shapes(self.cabin.position(t))
        if load == "oscillator":
            dQ_dT -= self.cabin.stiffness * np.outer(phip, phip)
            J[zrows + nt, :n] = self.cabin.stiffness * phip / self.cabin.mass
        if load == "mass":
            v, m = self.cabin.speed, self.cabin.mass
            xp = self.cabin.position(t)
            dQ_dT -= m * v**2 * np.outer(phip, modes.curvatures(xp))
            dQ_dV -= 2 * m * v * np.outer(phip, modes.slopes(xp))
            inverse = self._inverse_mass(phip)
            J[rows, :n], J[rows, n + nz:2 * n + nz] = inverse @ dQ_dT, inverse @ dQ_dV
            return
        J[rows, :n] = dQ_dT / modes.mass[:, None]
        J[rows, n + nz:2 * n + nz] = dQ_dV / modes.mass[:, None]

    def _inverse_mass(self, phip: np.ndarray) -> np.ndarray:
        """(M + m phi phi^T)^-1, dense N x N."""
        u = phip / self.modes.mass
        m = self.cabin.mass
        return np.diag(1.0 / self.modes.mass) - m * np.outer(u, u) / (1.0 + m * (u @ phip))


def build(scenario: Scenario) -> RopeSystem:
    """The equations of motion of a scenario."""
    return RopeSystem(modes=basis(scenario), tower=tower(scenario), cabin=cabin(scenario),
                      gravity=scenario.simulation.gravity)
