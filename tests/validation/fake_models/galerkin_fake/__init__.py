"""Exact quasi-static stand-in for the Galerkin family (tests only)."""
import fake_core


def solve_static(scenario):
    return fake_core.solve_static(scenario, 1.0, "galerkin")


def simulate(scenario, progress=None):
    return fake_core.simulate(scenario, progress, 1.0, "galerkin")
