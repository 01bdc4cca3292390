"""The scenario boundary: defaults, overrides, hashing and one-line errors."""

import dataclasses

import pytest

from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import Scenario, builtin_names, from_dict, load_scenario


def test_every_builtin_loads_and_the_default_is_reference():
    assert {"reference", "level1", "level2", "level3", "bare-string"} <= set(builtin_names())
    for name in builtin_names():
        assert load_scenario(name).name == name
    assert load_scenario().name == "reference"


def test_reference_holds_the_values_of_the_issue():
    s = load_scenario("reference")
    assert (s.rope.span, s.rope.tension, s.rope.mass_per_length, s.rope.damping) == (100.0, 196200.0, 6.4, 1.0)
    assert s.rope.right_anchor == "counterweight"
    assert (s.support.type, s.support.pivot, s.support.half_spacing, s.support.axle_height) == (
        "rocker",
        (55.0, 0.0),
        5.0,
        0.3,
    )
    assert (s.support.body_mass, s.support.body_inertia, s.support.sheave_mass) == (150.0, 400.0, 40.0)
    assert (s.cabin.load, s.cabin.mass, s.cabin.suspension_stiffness, s.cabin.speed) == ("oscillator", 400.0, 1e6, 20.0)
    assert s.output.probes == (25.0, 50.0, 75.0) and s.galerkin.modes == 128 and s.simulation.duration == 5.0
    # J_pivot = 400 + 150 * 0.3^2 + 2 * 40 * (5^2 + 0.3^2)
    assert s.support.pivot_inertia == pytest.approx(400 + 150 * 0.09 + 80 * 25.09)


def test_overrides_are_typed_and_change_the_hash():
    base = load_scenario("level1")
    heavy = load_scenario("level1", ["cabin.mass=800", "support.type=fixed", "output.probes=[10, 20.5]"])
    assert heavy.cabin.mass == 800.0 and heavy.output.probes == (10.0, 20.5)
    assert heavy.hash() != base.hash() and load_scenario("level1").hash() == base.hash()


def test_scenario_is_frozen_and_round_trips_through_plain_data():
    s = load_scenario()
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.rope.span = 3.0  # type: ignore[misc]
    assert from_dict(s.to_dict()).hash() == s.hash()


@pytest.mark.parametrize(
    "overrides, fragment",
    [
        (["bogus.key=1"], "bogus: unknown key"),
        (["rope.colour=1"], "rope.colour: unknown key"),
        (["cabin.mass=-5"], "cabin.mass: must be > 0"),
        (["rope.span='long'"], "rope.span: expected a number"),
        (["support.pivot=[150, 0]"], "outside the span"),
        (["cabin.speed=175.1"], "wave speed"),
        (["support.type=tripod"], "support.type: must be one of"),
        (["rope.tension=nan"], "rope.tension: must be finite"),
        (["galerkin.modes=2.5"], "galerkin.modes: expected an integer"),
    ],
)
def test_bad_input_names_the_key_on_one_line(overrides, fragment):
    with pytest.raises(ScenarioError) as info:
        load_scenario("reference", overrides)
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_all_problems_are_reported_at_once():
    with pytest.raises(ScenarioError) as info:
        load_scenario("reference", ["cabin.mass=-1", "bogus=1", "rope.damping=-2"])
    text = str(info.value)
    assert "cabin.mass" in text and "bogus" in text and "rope.damping" in text


def test_support_keys_of_another_type_are_refused():
    with pytest.raises(ScenarioError, match="support.sheave_x: not used by support type 'rocker'"):
        load_scenario("reference", ["support.sheave_x=[50.0]"])


def test_malformed_toml_and_missing_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[rope\nspan = 1\n")
    with pytest.raises(ScenarioError, match="malformed TOML"):
        load_scenario(bad)
    with pytest.raises(ScenarioError, match="neither a built-in"):
        load_scenario("no-such-scenario")


def test_defaults_are_a_valid_scenario():
    assert from_dict({}).hash() == Scenario().hash()
