"""Stand-in for the Galerkin family (tests only): exact solutions with an error C (L/modes)^2."""

import fake_core


def solve_static(scenario):
    return fake_core.solve_static(scenario, "galerkin")


def simulate(scenario, progress=None):
    return fake_core.simulate(scenario, "galerkin", progress)
