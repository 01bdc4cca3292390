"""The multibody "mass" cabin on its tie (mbs.kink_compliance) agrees with Galerkin's at the scenario's elements."""

from __future__ import annotations

from galerkin.model import simulate as galerkin_simulate
from mbs_ropeway.model import simulate as mbs_simulate
from ropeway_spec.scenario import load_scenario
from validation import metrics
from validation.compare import common_dynamic


def test_the_tied_mass_agrees_at_the_scenario_elements():
    # The reference with a 400 kg mass cabin, 200 elements, section 2's measure on the checked window
    # (until 5 m before the anchor). Riding the cable's centre line the multibody mass lay 6.4 % from
    # Galerkin in the filtered sheave-2 force (3.5 % sheave 1, 2.2 % the rocker angle); hung from its
    # carriage on the missing compliance 1.4 / 1.4 / 0.9 %. Held to half section 2's tolerances.
    s = load_scenario("reference", ["cabin.load=mass", "simulation.duration=4.8"])
    pair = common_dynamic(galerkin_simulate(s), mbs_simulate(s), True)
    checks = {c.name: c for c in metrics.dynamic_checks("t", pair, ("galerkin", "mbs"), s.rope.span)}
    for name in ("sheave 1 force, filtered", "sheave 2 force, filtered", "rocker angle"):
        assert abs(checks[name].difference) < 0.5 * checks[name].tolerance, (name, checks[name].difference)
