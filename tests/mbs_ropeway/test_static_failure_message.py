"""A multibody static solve that fails names the turning towers' own keys (exit 2 as bad input)."""

import pytest

from mbs_ropeway import integrators
from mbs_ropeway.model import solve_static
from ropeway_spec.errors import ScenarioError, SolverError
from ropeway_spec.scenario import load_scenario


def _fail(*_args, **_kwargs):
    raise SolverError("Exudyn static solver failed")


@pytest.mark.parametrize(
    "name, keys, absent",
    [
        ("reference", ["support.axle_height", "support.body_mass"], "level"),
        ("battery4", ["support.level", "pivots"], "axle_height"),
        ("line", ["support[0].level", "support[1].level", "support[2].level"], "rocker"),
    ],
)
def test_the_message_names_the_towers_keys(monkeypatch, name, keys, absent):
    monkeypatch.setattr(integrators, "solve_static", _fail)
    with pytest.raises(ScenarioError) as caught:
        solve_static(load_scenario(name))
    message = str(caught.value)
    assert all(k in message for k in keys), message
    assert absent not in message.rsplit(":", 1)[0], message  # the model's words, before Exudyn's
    assert "Exudyn static solver failed" in message
