"""The shared contract of every formulation: scenario, results, errors, model families.

It imports nothing else of the project. The formulations (galerkin,
mbs_ropeway, cableway.ode, cableway.mbs) import only this package and their
own; the comparison (validation) and the application (ropeway_xcheck) sit
above them.
"""
