"""Formulation 1: the rope as Galerkin sine modes (see galerkin.model).

Modules: modes (basis and diagonal modal matrices), supports (contact law,
sprung sheaves, rocker kinematics), cabin (the three load models), system
(equations of motion), static (nonlinear static equilibrium), integrators
(the solver table), holds, marcher and modal (the fast exponential integrator),
signals (output signals), model (the two entry points).
"""

from galerkin.model import simulate, solve_static

__all__ = ["simulate", "solve_static"]
