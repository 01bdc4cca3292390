"""The graded mesh (mbs.tower_element_length > 0): fine elements over the towers, long ones between."""

from __future__ import annotations

import numpy as np
import pytest

from mbs_ropeway import geometry
from mbs_ropeway.model import simulate, solve_static
from mbs_ropeway.settings import estimate
from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import load_scenario
from validation.filters import lowpass

GRADED = ["mbs.elements=100", "mbs.tower_element_length=0.25"]
SCENARIOS = [
    ("battery4", GRADED),
    ("battery4", GRADED + ["mbs.tower_zone=0"]),
    ("reference", ["mbs.tower_element_length=0.1"]),
    ("towers2", ["mbs.elements=100", "mbs.tower_element_length=0.2"]),
    ("battery8-hold-down", ["mbs.elements=100", "mbs.tower_element_length=0.2"]),
    ("battery4", ["mbs.elements=100", "mbs.tower_element_length=3.0"]),  # longer than span / elements
    ("bare-string", ["mbs.elements=50", "mbs.tower_element_length=0.25"]),  # no tower: 50 uniform elements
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
    # the battery. Measured: roller forces 1.2e-6 of the largest, beam angles 2.5e-6 of the largest, rope
    # height under the cabin 1.4e-5 m (the settled hinges move it by 0.12 mm; unsettled, mbs.settle_hinges =
    # false: 4.5e-6, 1.2e-5 and 2.6e-6 m). Uniform 100 (1 m over the battery) is 7.3e-5, 3.0e-4 and 1.2 mm off.
    cabin = ["cabin.position=52.5", "cabin.load=force"]
    uniform = solve_static(load_scenario("battery4", ["mbs.elements=400", *cabin]))
    graded = solve_static(load_scenario("battery4", [*GRADED, *cabin]))
    assert graded.solver["elements"] == 160 and uniform.solver["elements"] == 400
    forces, angles = uniform.sheave_forces, uniform.beam_angles
    assert np.max(np.abs(graded.sheave_forces - forces)) < 1.5e-5 * np.max(np.abs(forces))
    assert np.max(np.abs(graded.beam_angles - angles)) < 3.0e-5 * np.max(np.abs(angles))

    def under_cabin(result):
        return float(result.w[np.argmin(np.abs(result.x - 52.5))])

    assert abs(under_cabin(graded) - under_cabin(uniform)) < 2.0e-5


def _filtered_and_angles(a, b, keep=slice(None)):
    """Largest difference of the 20 Hz filtered roller forces and of the beam angles, each over the
    largest value of run ``a``."""
    fa, fb = (lowpass(r.t, r.sheave_forces)[keep] for r in (a, b))
    angles_a, angles_b = a.beam_angles[keep], b.beam_angles[keep]
    return (
        np.max(np.abs(fb - fa)) / np.max(np.abs(fa)),
        np.max(np.abs(angles_b - angles_a)) / np.max(np.abs(angles_a)),
    )


def test_dynamic_battery4_cabin_onto_the_battery():
    # 0.6 s, the cabin from 44 m (1 m elements) over the graded ramp onto the battery (56 m), graded
    # (160 elements) against uniform 400; 9 s for both. Measured: filtered roller forces 1.3 % of the
    # largest, beam angles 0.26 %. Uniform 200 (0.5 m over the battery) is 3.0 % and 0.86 % off, uniform
    # 100: 5.9 % and 3.1 %.
    short = ["cabin.position=44.0", "simulation.duration=0.6"]
    uniform = simulate(load_scenario("battery4", ["mbs.elements=400", *short]))
    graded = simulate(load_scenario("battery4", [*GRADED, *short]))
    assert graded.cabin_x[-1] == pytest.approx(56.0)
    forces, angles = _filtered_and_angles(uniform, graded)
    assert forces < 0.025 and angles < 0.006


@pytest.mark.slow
def test_dynamic_battery4_graded_against_uniform_400():
    # The whole run until the cabin is 5 m short of the right anchor. The long elements matter once the
    # cabin runs on them near the battery (an element passed every 50 ms at 20 m/s, the filter's 20 Hz):
    # at 1 m (mbs.elements = 100, 160 elements) roller 4 lies 7.5 % from uniform 400, at 0.5 m
    # (mbs.elements = 200, 238 elements) the filtered forces lie 1.8 % and the beam angles 1.1 % from it
    # (uniform 200: 2.7 % and 1.8 %).
    uniform = simulate(load_scenario("battery4", ["mbs.elements=400"]))
    graded = simulate(load_scenario("battery4", ["mbs.elements=200", "mbs.tower_element_length=0.25"]))
    assert graded.solver["elements"] == 238
    forces, angles = _filtered_and_angles(uniform, graded, uniform.cabin_x <= 95.0)
    assert forces < 0.035 and angles < 0.025


def test_a_sheave_on_an_anchor_has_no_node_of_its_own():
    # the graded mesh puts a node on any contact point, except within MIN_CONTACT_GAP of an anchor or
    # another contact point (the uniform mesh's message asks for more elements or a graded mesh)
    s = load_scenario("level1", [*GRADED, "support.sheave_x=[0.0005, 60.0]"])
    with pytest.raises(ScenarioError, match="mbs.tower_element_length: the sheave at x = 0.0005 m") as info:
        geometry.mesh(s)
    assert "no node of its own" in str(info.value) and "\n" not in str(info.value)
    with pytest.raises(
        ScenarioError, match="mbs.elements: 100 elements give the sheave at x = 0.0005 m no node"
    ) as info:
        geometry.mesh(load_scenario("level1", ["mbs.elements=100", "support.sheave_x=[0.0005, 60.0]"]))
    assert "use more elements or a graded mesh (mbs.tower_element_length)" in str(info.value)
