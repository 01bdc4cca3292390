"""The quasi-static stand-in scaled by SCALE (tests set it to pass or fail checks)."""
import fake_core

SCALE = {"value": 1.002}


def solve_static(scenario):
    return fake_core.solve_static(scenario, SCALE["value"], "mbs")


def simulate(scenario, progress=None):
    return fake_core.simulate(scenario, progress, SCALE["value"], "mbs")
