"""A "mass" cabin leaves the rope 5 cm before its end (mbs_ropeway.dynamics.MASS_LEAVE_MARGIN).

Its carriage carries the cabin's mass onto a rope piece whose stiffness grows without bound at the anchor:
battery4's mass variant at 0.5 ms failed Newton on the step after the carriage left 8 mm before the end
(`ropeway validate battery4`, the modelling section), and from 90 m the same failed in 4 of 6 starts within
the last centimetre; with the margin 12 of 12 ran.
"""

import numpy as np
import pytest

from mbs_ropeway.dynamics import MASS_LEAVE_MARGIN, _leave_step_time, simulate
from ropeway_spec.scenario import load_scenario


def test_a_mass_cabin_leaves_the_margin_before_a_force_cabin():
    s = load_scenario("battery4")
    h, v = s.mbs.step, s.cabins[0].speed
    force = _leave_step_time(s, s.rope.span)
    mass = _leave_step_time(s.with_values(**{"cabin.load": "mass"}), s.rope.span)
    assert force - mass == pytest.approx(MASS_LEAVE_MARGIN / v, abs=h + 1e-12)
    assert s.cabins[0].position + v * mass <= s.rope.span - MASS_LEAVE_MARGIN + 1e-9


@pytest.mark.parametrize("position", [90.0005, 90.0027])
def test_a_mass_cabin_runs_onto_the_anchor_end(position):
    # both starts failed before the margin ("convergence failed after 25 iterations" on the step after leaving)
    s = load_scenario("battery4", ["cabin.load=mass", f"cabin.position={position}", "simulation.duration=0.5"])
    r = simulate(s)
    assert r.t[-1] == pytest.approx(0.5) and np.all(np.isfinite(r.sheave_forces))
