"""Formulation 2: the rope as Exudyn ANCF cable elements.

``solve_static(scenario) -> StaticResult`` and ``simulate(scenario,
progress=None) -> DynamicResult`` (mbs_ropeway.model) follow
ropeway_spec.results; mbs_ropeway.system assembles the Exudyn system with
its sensors. The package itself imports nothing, so that the family table
(mbs_ropeway.family) loads without Exudyn.
"""
