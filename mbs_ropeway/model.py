"""The two entry points of the multibody formulation (contract of ropeway_spec.results)."""

from mbs_ropeway.dynamics import simulate
from mbs_ropeway.static import solve_static

__all__ = ["simulate", "solve_static"]
