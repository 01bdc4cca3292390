"""The graded mesh (mbs.tower_element_length > 0): fine elements over the towers, long ones between."""

from __future__ import annotations

import numpy as np
import pytest

from mbs_ropeway import geometry
from mbs_ropeway.model import simulate, solve_static
from mbs_ropeway.settings import estimate
from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import load_scenario

GRADED = ["mbs.elements=100", "mbs.tower_element_length=0.25"]
SCENARIOS = [
    ("battery4", GRADED),
    ("battery4", GRADED + ["mbs.tower_zone=0"]),
    ("reference", ["mbs.tower_element_length=0.1"]),
    ("towers2", ["mbs.elements=100", "mbs.tower_element_length=0.2"]),
    ("battery8-hold-down", ["mbs.elements=100", "mbs.tower_element_length=0.2"]),
    ("battery4", ["mbs.elements=100", "mbs.tower_element_length=3.0"]),  # longer than span / elements
]


def _uniform_mesh_as_before(scenario):
    """geometry.mesh as it was before the graded mesh (main 6cdfbd5), to hold the default to it."""
    span, count = scenario.rope.span, scenario.mbs.elements
    x = np.linspace(0.0, span, count + 1)
    at, material = geometry.material_map(scenario)
    moved = set()
    for xc in geometry.all_contact_points(scenario)[:, 0]:
        xm = float(np.interp(xc, at, material))
        i = int(np.argmin(np.abs(x - xm)))
        x[i] = xm
        moved.add(i)
    return x, moved


@pytest.mark.parametrize(("name", "overrides"), SCENARIOS)
def test_graded_mesh_properties(name, overrides):
    s = load_scenario(name, overrides)
    x, moved = geometry.mesh(s)
    lengths = np.diff(x)
    fine = min(s.mbs.tower_element_length, s.rope.span / s.mbs.elements) * (1 + geometry.LENGTH_SLACK)
    assert x[0] == 0.0 and x[-1] == s.rope.span and np.all(lengths > 0)
    # every contact point's material is a mesh point, the hinge's
    at, material = geometry.material_map(s)
    contacts = np.interp(geometry.all_contact_points(s)[:, 0], at, material)
    assert len(moved) == len(contacts) == s.sheave_count
    assert np.array_equal(np.sort(x[sorted(moved)]), np.sort(contacts))
    # every element reaching into a tower's zone is at most the set length, the others at most span / elements
    zones = geometry.tower_zones(s, at, material)
    assert len(zones) == sum(1 for t in s.towers if t.type != "none")
    for lo, hi in zones:
        near = (x[1:] > lo) & (x[:-1] < hi)
        assert near.any() and lengths[near].max() <= fine
        assert hi - lo == pytest.approx(np.ptp(contacts[(contacts >= lo) & (contacts <= hi)]) + 2 * s.mbs.tower_zone)
    assert lengths.max() <= s.rope.span / s.mbs.elements * (1 + geometry.LENGTH_SLACK)
    # graded: neighbours within GRADING
    ratio = np.maximum(lengths[1:] / lengths[:-1], lengths[:-1] / lengths[1:])
    assert ratio.max() <= geometry.GRADING
    # the count the memory estimate uses is the mesh's
    assert geometry.element_count(s) == len(lengths)


def test_graded_mesh_counts():
    # battery4 at 0.25 m over the battery (51.5..58.5 m) and 5 m beyond, 1 m elsewhere: 160 elements (400
    # uniform); the ramps add about ln(1 / 0.25) / ln(1.2) = 7.6 elements a side
    s = load_scenario("battery4", GRADED)
    lengths = np.diff(geometry.mesh(s)[0])
    assert len(lengths) == 160
    assert np.sum(lengths <= 0.25 * (1 + geometry.LENGTH_SLACK)) == pytest.approx(17.0 / 0.25, abs=3)
    # the memory estimate counts the real nodes: 160 + 1 + 2 per sheave, not 100 + 1 + 2 per sheave
    memory = estimate(s.mbs, s, "static")[0]
    assert memory.value == pytest.approx(20_000.0 * (160 + 1 + 2 * 4))
    assert "mbs.tower_element_length" in memory.keys


def test_close_sheaves_stay_graded():
    # two fixed sheaves 0.55 m apart: three elements of 0.18 m between them would stand next to 0.25 m
    # (1.36x); the target is lowered at both contact points, so the mesh grades into and out of the gap
    s = load_scenario(
        "level1",
        [
            *GRADED,
            "support.sheave_x=[50.0, 50.55]",
            "support.sheave_top=[0.0, 0.0]",
            "support.sheave_radius=0.25",
        ],
    )
    x, moved = geometry.mesh(s)
    lengths = np.diff(x)
    ratio = np.maximum(lengths[1:] / lengths[:-1], lengths[:-1] / lengths[1:])
    first, second = sorted(moved)
    assert second - first == 3 and ratio.max() <= geometry.GRADING
    assert lengths[first:second].max() < 0.2


@pytest.mark.parametrize("name", ["battery4", "reference", "towers2", "level1"])
def test_zero_length_is_the_uniform_mesh_of_before(name):
    for overrides in ([], ["mbs.tower_element_length=0", "mbs.tower_zone=12"]):
        s = load_scenario(name, overrides)
        x, moved = geometry.mesh(s)
        before, moved_before = _uniform_mesh_as_before(s)
        assert np.array_equal(x, before) and moved == moved_before
        assert geometry.element_count(s) == s.mbs.elements
        memory = estimate(s.mbs, s, "static")[0]
        assert memory.value == 20_000.0 * (s.mbs.elements + 1 + 2 * s.sheave_count) and memory.keys == "mbs.elements"


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("mbs.tower_element_length=-0.25", "mbs.tower_element_length: must be >= 0"),
        ("mbs.tower_zone=-1", "mbs.tower_zone: must be >= 0"),
    ],
)
def test_bad_input_names_the_key(override, key):
    with pytest.raises(ScenarioError, match=key) as info:
        load_scenario("battery4", [override])
    assert "\n" not in str(info.value)


def test_static_battery4_graded_against_uniform_400():
    # cabin between rollers 1 and 2 (52.5 m): graded (160 elements) against uniform 400, both 0.25 m over
    # the battery. Measured: roller forces 4.5e-6 of the largest, beam angles 1.2e-5 of the largest, rope
    # height under the cabin 2.6e-6 m. Uniform 100 (1 m over the battery) is 7.3e-5, 3.0e-4 and 1.2 mm off.
    cabin = ["cabin.position=52.5", "cabin.load=force"]
    uniform = solve_static(load_scenario("battery4", ["mbs.elements=400", *cabin]))
    graded = solve_static(load_scenario("battery4", [*GRADED, *cabin]))
    assert graded.solver["elements"] == 160 and uniform.solver["elements"] == 400
    forces, angles = uniform.sheave_forces, uniform.beam_angles
    assert np.max(np.abs(graded.sheave_forces - forces)) < 1.5e-5 * np.max(np.abs(forces))
    assert np.max(np.abs(graded.beam_angles - angles)) < 3.0e-5 * np.max(np.abs(angles))

    def under_cabin(result):
        return float(result.w[np.argmin(np.abs(result.x - 52.5))])

    assert abs(under_cabin(graded) - under_cabin(uniform)) < 1.0e-5


@pytest.mark.slow
def test_dynamic_battery4_graded_against_uniform_400():
    # 4.85 s (the cabin 5 m short of the right anchor), 20 Hz filtered roller forces and beam angles
    measured = {}
    for label, overrides in (("uniform", ["mbs.elements=400"]), ("graded", GRADED)):
        measured[label] = simulate(load_scenario("battery4", [*overrides, "simulation.duration=4.85"]))
    from validation.filters import lowpass  # noqa: PLC0415

    u, g = measured["uniform"], measured["graded"]
    fu, fg = (lowpass(r.t, r.sheave_forces) for r in (u, g))
    assert np.max(np.abs(fg - fu)) < 0.01 * np.max(np.abs(fu))
    assert np.max(np.abs(g.beam_angles - u.beam_angles)) < 0.01 * np.max(np.abs(u.beam_angles))


def test_a_sheave_on_an_anchor_has_no_node_of_its_own():
    # the graded mesh puts a node on any contact point, except within MIN_CONTACT_GAP of an anchor or
    # another contact point; the uniform mesh's message asks for more elements, which cannot help here
    s = load_scenario("level1", [*GRADED, "support.sheave_x=[0.0005, 60.0]"])
    with pytest.raises(ScenarioError, match="mbs.tower_element_length: the sheave at x = 0.0005 m") as info:
        geometry.mesh(s)
    assert "no node of its own" in str(info.value) and "\n" not in str(info.value)
    with pytest.raises(ScenarioError, match="mbs.elements: 100 elements give the sheave at x = 0.0005 m no node"):
        geometry.mesh(load_scenario("level1", ["mbs.elements=100", "support.sheave_x=[0.0005, 60.0]"]))
