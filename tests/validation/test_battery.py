"""The roller battery at the contract: scenario input, outputs, and the exact reference itself."""

import json

import numpy as np
import pytest
from battery_cases import exact_battery, one_level
from test_reference_statics import exact_rocker_angle

from ropeway_spec.battery import roller_offsets
from ropeway_spec.errors import ScenarioError
from ropeway_spec.results import DynamicResult, StaticResult
from ropeway_spec.scenario import load_scenario
from validation import exact
from validation.outputs import rollers, summary
from validation.sections.dynamic import beam_table

LEVEL = "{half_spacing=1.0, axle_height=0.2, mass=40.0, inertia=8.0}"


def test_battery4_loads_as_a_tree_of_three_beams_and_four_rollers():
    s = load_scenario("battery4")
    assert s.support.type == "battery" and len(s.support.level) == 2
    assert (s.support.sheave_count, s.support.beam_count, s.support.has_rocker_angle) == (4, 3, False)
    assert [55.0 + x for x in roller_offsets(s.support.level)] == [51.5, 53.5, 56.5, 58.5]
    assert load_scenario("reference").support.beam_count == 1 and one_level(load_scenario()).support.has_rocker_angle


@pytest.mark.parametrize(
    "overrides, fragment",
    [
        (["support.level=[]"], "support.level: a battery needs at least one level"),
        ([f"support.level=[{LEVEL.replace('1.0', '0.0', 1)}]"], "support.level[0].half_spacing: must be > 0"),
        ([f"support.level=[{LEVEL.replace('1.0', '-2.0', 1)}]"], "support.level[0].half_spacing: must be > 0"),
        (
            [f"support.level=[{LEVEL}, {LEVEL.replace('1.0', '1.1', 1)}]"],
            "support.level[0].half_spacing: rollers 2 and 3",
        ),
        (
            [f"support.level=[{LEVEL}, {LEVEL.replace('1.0', '0.2', 1)}]"],
            "support.level[1].half_spacing: rollers 1 and 2",
        ),
        (["support.level=[{half_spacing=2.0}]"], "support.level[0].mass: required"),
        (["support.level=[{half_spacing=2.0, axle_height=0.1, mass=1.0, inertia=1.0, colour=1}]"], "colour: unknown"),
        (["support.half_spacing=2.0"], "support.half_spacing: not used by support type 'battery'"),
        (["support.pivot=[98.0, 0.0]"], "support.pivot: roller 4"),
    ],
)
def test_bad_battery_input_is_one_line_naming_the_key(overrides, fragment):
    with pytest.raises(ScenarioError) as info:
        load_scenario("battery4", overrides)
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_a_level_on_a_rocker_is_refused():
    with pytest.raises(ScenarioError, match="support.level: not used by support type 'rocker'"):
        load_scenario("reference", [f"support.level=[{LEVEL}]"])


def test_exact_one_level_battery_is_the_exact_rocker():
    # The battery reference (moment balance of each beam's free body) with one level against the
    # rocker's (the moment of the whole rocker, tests/validation/test_reference_statics.py).
    for position in (25.0, 70.0):
        rocker = load_scenario("reference", [f"cabin.position={position}"])
        angle, forces = exact_rocker_angle(rocker)
        angles, battery_forces, _ = exact_battery(one_level(rocker))
        assert abs(angles[0] - angle) < 1e-12 and np.allclose(battery_forces, forces, rtol=1e-10)


def test_exact_battery_moments_vanish_and_balance_the_whole_battery():
    # At the root every beam balances; the forces and weights together balance about the tower pivot too
    # (the vertical push: battery_moments without slopes; the normal one is test_exact's hand check and the
    # Galerkin battery's statics against it).
    s = load_scenario("battery4", ["cabin.position=30", "cabin.load=force", "galerkin.roller_push=vertical"])
    angles, forces, tops = exact_battery(s)
    sup, g = s.support, s.simulation.gravity
    levels = [(lv.half_spacing, lv.axle_height, lv.mass) for lv in sup.level]
    moments = exact.battery_moments(forces, sup.pivot, levels, sup.sheave_radius, sup.sheave_mass, angles, g)
    assert np.abs(moments).max() < 1e-9 * forces.sum()
    assert np.all(np.diff(tops[:, 0]) > 0) and np.all(forces > 0)


def test_outputs_name_every_beam_and_summarise_every_roller(tmp_path):
    s = load_scenario("battery4", ["simulation.duration=0.1"])
    t = np.linspace(0.0, 0.1, 51)
    forces = np.column_stack([2400.0 + 100 * np.sin(40 * t) * (i + 1) for i in range(4)])
    forces[20:30, 1] = 0.0
    static = StaticResult("x", t, 0 * t, 0.01, forces[0], np.zeros((4, 2)), 0.0, 0.0, 0.0, beam_angles=np.ones(3))
    zeros = np.zeros_like(t)
    run = DynamicResult(
        "x", static, t, zeros, zeros, zeros, zeros, forces, zeros, np.zeros(0), np.zeros((51, 0)), np.zeros(2),
        np.zeros((51, 2)), 0.0, beam_angles=np.column_stack([t, 2 * t, 3 * t]),
    )  # fmt: skip
    columns = run.columns(with_rocker=True)
    assert [c for c in columns if "angle" in c] == ["beam1_angle", "beam2_angle", "beam3_angle"]
    data = summary(s, static, run, "test")
    assert {"beam3_angle", "sheave4_force"} <= set(data["peaks"]) and len(data["rollers"]) == 4
    second = rollers(run)[1]
    assert second["roller"] == 2 and second["min_force_N"] == 0.0 and second["liftoff_time_s"] > 0
    assert second["dynamic_factor"] == pytest.approx(second["peak_filtered_force_N"] / forces[0, 1])
    assert json.loads(json.dumps(static.to_dict()))["beam_angles"] == [1.0, 1.0, 1.0]


def test_battery8_hold_down_keeps_every_roller_pressed_with_the_cabin_anywhere():
    # The compression tower: eight hold-down rollers (three levels hanging below the pivot) whose bottoms
    # lie 1.75 m below the anchors' line. On the exact string with every beam in moment balance the rope
    # presses up into every roller with the cabin standing anywhere on the span: measured at least 939 N
    # (cabin at 54 m, by roller 4; without a cabin 1431 N), beams within 32 mrad of level, over
    # 1 m steps from 5 to 95 m; checked here at the span's quarter points and every 2 m over the battery.
    s = load_scenario("battery8-hold-down")
    sup = s.support
    assert (sup.type, sup.side, len(sup.level), sup.sheave_count, sup.beam_count) == ("battery", "below", 3, 8, 7)
    assert np.allclose([55.0 + x for x in roller_offsets(sup.level)], [49.9, 51.1, 52.9, 54.1, 55.9, 57.1, 58.9, 60.1])
    tower = exact.BatteryTower(
        tuple(sup.pivot),
        tuple((lv.half_spacing, lv.axle_height, lv.mass) for lv in sup.level),
        sup.sheave_radius,
        sup.sheave_mass,
        sup.contact_stiffness,
        side=-1.0,
    )
    rope, g = s.rope, s.simulation.gravity
    weakest, turned = np.inf, 0.0
    for x in (25.0, *np.arange(48.0, 63.0, 2.0), 75.0):
        r = exact.tower_contacts(rope.span, rope.tension, rope.mass_per_length, g, [tower], [(x, s.cabin.mass * g)])
        angles, forces = r.angles, r.forces
        weakest, turned = min(weakest, float(-forces.max())), max(turned, float(np.abs(angles).max()))
    assert weakest > 900.0 and turned < 0.035


def test_the_report_tables_every_beam_of_both_formulations():
    # Section 2's beam table: per beam (battery4: three) each formulation's static angle, max, min and swing in
    # mrad, then their largest difference over the run; the numbers are the runs' own.
    s = load_scenario("battery4", ["simulation.duration=0.1"])
    t = np.linspace(0.0, 0.1, 51)
    zeros, forces = np.zeros_like(t), np.full((51, 4), 2400.0)

    def run(model: str, scale: float) -> DynamicResult:
        static = StaticResult(model, t, 0 * t, 0.01, forces[0], np.zeros((4, 2)), 0.0, 0.0, 0.0,
                              beam_angles=np.array([1e-3, 2e-3, 3e-3]))  # fmt: skip
        angles = scale * np.column_stack([1e-3 + t, 2e-3 - t, 3e-3 + 0 * t])
        return DynamicResult(
            model, static, t, zeros, zeros, zeros, zeros, forces, zeros, np.zeros(0), np.zeros((51, 0)),
            np.zeros(2), np.zeros((51, 2)), 0.0, beam_angles=angles,
        )  # fmt: skip

    table = beam_table(s, [run("galerkin", 1.0), run("mbs", 1.1)])
    assert len(table.rows) == 3 * 3 and table.rows[0][:4] == ["1", "1", "1", "galerkin"]
    first = table.rows[0]
    assert [float(v) for v in first[4:]] == pytest.approx([1.0, 101.0, 1.0, 100.0])
    assert table.rows[2][3] == "largest difference" and float(table.rows[2][-1]) == pytest.approx(10.1)
