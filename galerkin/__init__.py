"""Formulation 1: the rope as Galerkin sine modes (entry points in galerkin.model).

Modules: settings (the [galerkin] table), modes (basis and diagonal modal
matrices), contact (the penalty contact law), supports (sprung sheaves,
rocker kinematics), cabin (the load models), carriage (the cable-way
vehicle's equations), system (equations of
motion), points (the point-force laws), static (nonlinear static
equilibrium), integrators (the solver table), holds, marcher and modal (the
fast exponential integrator: propagators, the step's data and algebra, the
march), signals (output signals), model (the two entry points). The package
itself imports nothing, so that the family table (galerkin.family) loads
without the solvers.
"""
