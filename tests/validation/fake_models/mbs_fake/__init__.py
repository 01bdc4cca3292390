"""Stand-in for the multibody family (tests only): exact solutions with an error C1 (L/elements) + C2 step^2,
and the differences tests inject (INJECT, keys as fake_core.NO_INJECTION)."""

import fake_core

INJECT = dict(fake_core.NO_INJECTION)


def solve_static(scenario):
    return fake_core.solve_static(scenario, "mbs", INJECT)


def simulate(scenario, progress=None):
    return fake_core.simulate(scenario, "mbs", progress, INJECT)
