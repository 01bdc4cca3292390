"""Resonance speeds: the passages and the beams' frequencies of one tower, several towers and batteries."""

import pytest

from ropeway_spec.scenario import load_scenario
from studies.resonance import frequencies, passages, resonances


def test_one_tower_keeps_its_passages_and_its_rocker():
    s = load_scenario("reference")  # sheaves at 50 and 60 m on a 100 m span
    assert passages(s) == [("sheave spacing", 10.0), ("left segment", 50.0), ("right segment", 40.0), ("span", 100.0)]
    rope, beams = frequencies(s)
    assert list(beams) == ["rocker"] and 1.0 < beams["rocker"] < 10.0
    assert beams["rocker"] not in rope and all(rope[1:] >= rope[:-1])


def test_several_towers_give_each_tower_and_each_segment():
    s = load_scenario("towers2")  # fixed sheaves at 30 and 31.5 m, a rocker's at 62.5 and 67.5 m
    assert passages(s) == [
        ("tower 1 sheaves", 1.5),
        ("tower 2 sheaves", 5.0),
        ("segment 1", 30.0),
        ("segment 2", 31.0),
        ("segment 3", 32.5),
        ("span", 100.0),
    ]


def test_a_battery_has_one_frequency_per_beam_and_its_resonances_are_passage_times():
    s = load_scenario("battery4")  # rollers from 51.5 to 58.5 m
    assert dict(passages(s))["sheave spacing"] == pytest.approx(7.0)
    _, beams = frequencies(s)
    assert list(beams) == ["beam 1", "beam 2", "beam 3"] and len(set(beams.values())) == 3
    found = resonances(s, 2.0, 40.0)
    assert found and all(2.0 <= r.speed <= 40.0 and r.speed == pytest.approx(r.length * r.frequency) for r in found)
    assert [r.speed for r in found] == sorted(r.speed for r in found)
