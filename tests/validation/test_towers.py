"""Several towers at the contract: the scenario format, bad input, output names and the exact reference."""

import json

import numpy as np
import pytest
from towers_cases import fixed_and_rocker, two_batteries

from ropeway_spec.errors import ScenarioError
from ropeway_spec.results import DynamicResult, StaticResult
from ropeway_spec.scenario import from_dict, load_scenario
from validation import exact, metrics
from validation.outputs import rollers, summary


def test_towers2_loads_two_towers_left_to_right():
    s = load_scenario("towers2")
    assert [t.type for t in s.towers] == ["fixed", "rocker"]
    assert (s.sheave_count, s.beam_count, s.has_rocker_angle, s.one_rocker) == (4, 1, True, True)
    assert s.roller_towers() == [(1, 1), (1, 2), (2, 1), (2, 2)]
    assert isinstance(s.to_dict()["support"], list) and from_dict(s.to_dict()).hash() == s.hash()
    with pytest.raises(ScenarioError, match=r"support: this part handles one tower, the scenario has 2"):
        _ = s.support


def test_one_support_table_as_an_array_of_one_is_the_same_scenario():
    # [[support]] with one table is the one tower: the same resolved scenario, hash and keys as [support]
    data = load_scenario("reference").to_dict()
    data["support"] = [data["support"]]
    s = from_dict(data)
    assert s.hash() == load_scenario("reference").hash() and s.support.type == "rocker"


def test_overrides_address_a_tower_by_its_index():
    s = load_scenario("towers2", ["support[1].pivot=[66.0, 0.0]", "support[0].sheave_top=[0.6, 0.6]"])
    assert s.towers[1].pivot == (66.0, 0.0) and s.towers[0].sheave_top == (0.6, 0.6)
    assert s.with_values(**{"support[1].body_mass": 200.0}).towers[1].body_mass == 200.0


@pytest.mark.parametrize(
    "overrides, words",
    [
        (["support[1].pivot=[33.0, 0.0]"], "support[1].pivot: its first roller at x = 30.5 m crosses tower support[0]"),
        (
            ["support[1].pivot=[34.2, 0.0]"],
            "support[1].pivot: its first roller at x = 31.7 m overlaps tower support[0]",
        ),
        (["support[0].sheave_x=[30.0, 63.0]"], "support[1].pivot: its first roller at x = 62.5 m crosses"),
        (["support[1].pivot=[98.0, 0.0]"], "support[1].pivot: the right sheave at x = 100.5 m is outside the span"),
        (["support[0].sheave_x=[-1.0, 31.5]"], "support[0].sheave_x[0]: -1.0 m is outside the span"),
        (["support[0].type=none"], 'support[0].type: "none" cannot be one of several towers'),
        (["support[0].level=[{half_spacing=1.0}]"], "support[0].level: not used by support type 'fixed'"),
        (["support.pivot=[60.0, 0.0]"], "support is an array of tables; address one as support[i]"),
        (["support[2].pivot=[60.0, 0.0]"], "support[2]: support has 2 entries"),
    ],
)
def test_bad_towers_are_one_line_naming_the_key_exit_2_nothing_written(overrides, words, tmp_path, refused, no_solving):
    err = refused(["galerkin", "towers2", "--static", "--out", str(tmp_path / "out")], overrides)
    assert words in err, err
    assert list(tmp_path.iterdir()) == []


def test_a_battery_tower_crossing_its_neighbour_names_the_right_tower():
    with pytest.raises(
        ScenarioError,
        match=r"support\[1\].pivot: its first roller at x = 32.5 m crosses tower support\[0\]'s last at 33.5 m",
    ) as info:
        two_batteries(48.0).with_values(**{"support[1].pivot": [36.0, 0.0]})
    assert "\n" not in str(info.value)


def _dynamic(s, beams: int) -> DynamicResult:
    """A result of the shape the models give for ``s`` (forces 1 kN, lifted off between 0.1 and 0.2 s)."""
    t = np.arange(101) * 0.005
    n = s.sheave_count
    forces = np.full((len(t), n), 1000.0)
    forces[20:40, -1] = 0.0
    st = StaticResult("galerkin", np.linspace(0, 100, 11), np.zeros(11), 0.0, np.full(n, 1000.0), np.zeros((n, 2)),
                      48.0, 3924.0, 0.0, beam_angles=np.zeros(beams))  # fmt: skip
    zero = np.zeros_like(t)
    return DynamicResult("galerkin", st, t, 48 + 20 * t, zero, zero, zero, forces, zero, np.zeros(0),
                         np.zeros((len(t), 0)), np.zeros(2), np.zeros((len(t), 2)), 0.0,
                         beam_angles=np.zeros((len(t), beams)))  # fmt: skip


def two_rockers():
    data = load_scenario("towers2").to_dict()
    data["support"][0] = data["support"][1] | {"pivot": [30.0, 0.0]}
    return from_dict(data)


@pytest.mark.parametrize(
    "make, rocker, beams",
    [
        (lambda: load_scenario("towers2"), True, []),  # one beam in the whole scenario: rocker_angle
        (two_rockers, False, ["beam1_angle", "beam2_angle"]),  # a rocker per tower: one name per beam
        (lambda: two_batteries(48.0), False, [f"beam{j}_angle" for j in range(1, 7)]),
    ],
)
def test_output_columns_number_rollers_and_beams_over_all_towers(make, rocker, beams):
    s = make()
    r = _dynamic(s, s.beam_count)
    columns = list(r.columns(with_rocker=s.beam_count >= 1))
    assert ("rocker_angle" in columns) is rocker
    assert [c for c in columns if c.startswith("beam")] == beams
    assert [c for c in columns if c.startswith("sheave")] == [f"sheave{i + 1}_force" for i in range(s.sheave_count)]


def test_summary_rollers_and_lift_off_warnings_name_the_tower():
    s = two_batteries(48.0)
    r = _dynamic(s, 6)
    rows = rollers(r, s)
    assert [(row["roller"], row["tower"], row["tower_roller"]) for row in rows][3:5] == [(4, 1, 4), (5, 2, 1)]
    assert rows[-1]["liftoff_intervals"] and "tower" not in rollers(r)[0]
    data = json.loads(json.dumps(summary(s, r.static, r, "galerkin")))
    assert data["rollers"][-1]["tower"] == 2 and "sheave8_force" in data["peaks"]
    assert metrics.sheave_label(s, 8) == "tower 2 roller 4 (sheave 8)"
    assert metrics.sheave_label(load_scenario("battery4"), 3) == "sheave 3"


def test_exact_towers_hold_every_beam_in_moment_balance():
    # The exact reference itself: the rocker's moment (exact.rocker_moment, written independently of the
    # battery's moments, for the vertical push) vanishes at the solution, and the fixed tower is the string's
    # springs.
    s = fixed_and_rocker(48.0, ["galerkin.roller_push=vertical"])
    angles, forces, points = metrics.exact_towers(s)
    rocker = s.towers[1]
    moment = exact.rocker_moment(forces[2:], points[2:], rocker.pivot, angles[0], rocker.axle_height,
                                 rocker.body_mass + 2 * rocker.sheave_mass, s.simulation.gravity)  # fmt: skip
    assert abs(moment) < 1e-6 * forces[2:].max() * rocker.half_spacing
    fixed = s.towers[0]
    springs = [(x, y, fixed.contact_stiffness) for x, y in zip(fixed.sheave_x, fixed.sheave_top)]
    springs += [(x, y, rocker.contact_stiffness) for x, y in points[2:]]
    rope, g = s.rope, s.simulation.gravity
    _, direct = exact.string_static(points[:, 0], rope.span, rope.tension, rope.mass_per_length, g, springs,
                                    [(48.0, s.cabin.mass * g)])  # fmt: skip
    np.testing.assert_allclose(forces, direct, rtol=1e-12)
