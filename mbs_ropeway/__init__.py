"""Formulation 2: the rope as Exudyn ANCF cable elements.

``solve_static(scenario) -> StaticResult`` and ``simulate(scenario,
progress=None) -> DynamicResult`` follow validation.results; ``build`` in
mbs_ropeway.model assembles the Exudyn system with its sensors.
"""

from mbs_ropeway.dynamics import simulate
from mbs_ropeway.static import solve_static

__all__ = ["simulate", "solve_static"]
