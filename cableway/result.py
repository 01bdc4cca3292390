"""The result of a cable-way cabin run, shared by both of its formulations."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True, eq=False)
class CablewayResult:
    """One run of the cable-way cabin (trolley, bearing, swinging cabin)."""

    model: str
    """Formulation that produced it ("ode" or "mbs")."""
    t: np.ndarray
    """Output times, s."""
    s: np.ndarray
    """Trolley position along the track rope, m."""
    u: np.ndarray
    """Bearing excursion along the rope normal e_n, m."""
    beta_deg: np.ndarray
    """Cabin swing angle, deg (positive swinging back, downhill)."""
    excursion: np.ndarray
    """s(t) - s_d(t), m."""
    energy: np.ndarray
    """Total energy with the drum at rest, J: kinetic, gravity from y = 0, both
    springs from their rest lengths (the same reference in every formulation)."""
    wall_time_s: float
    """Wall time of the solve, s."""
    solver: dict[str, Any] = field(default_factory=dict)
    """Solver settings and statistics."""

    def columns(self) -> dict[str, np.ndarray]:
        """The timeseries.csv columns in their documented order."""
        return {"t": self.t, "s": self.s, "u": self.u, "beta_deg": self.beta_deg, "excursion": self.excursion}

    def to_dict(self) -> dict[str, Any]:
        """The result as plain data (arrays as lists), for a study's stored row."""
        data: dict[str, Any] = {name: getattr(self, name).tolist() for name in ARRAYS}
        return data | {"model": self.model, "wall_time_s": self.wall_time_s, "solver": dict(self.solver)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CablewayResult:
        """The result of :meth:`to_dict` back (the same numbers: JSON floats round-trip exactly)."""
        arrays = {name: np.asarray(data[name], dtype=float) for name in ARRAYS}
        return cls(model=data["model"], wall_time_s=float(data["wall_time_s"]), solver=dict(data["solver"]), **arrays)


#: The array fields of a result, in order.
ARRAYS = ("t", "s", "u", "beta_deg", "excursion", "energy")
