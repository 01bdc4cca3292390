"""Several cabins at the contract: the scenario format (an array of tables, a train), bad input, output names."""

import json

import numpy as np
import pytest

from ropeway_spec.errors import ScenarioError
from ropeway_spec.results import DynamicResult, StaticResult
from ropeway_spec.scenario import from_dict, load_scenario
from validation import validity
from validation.outputs import summary

TWO = """
[rope]
span = 100.0
[support]
type = "none"
[[cabin]]
load = "force"
position = 60.0
speed = 20.0
[[cabin]]
load = "oscillator"
mass = 300.0
position = 30.0
speed = 20.0
[galerkin]
solver = "LSODA"
"""


def test_cabins2_is_a_train_of_two_behind_the_first():
    s = load_scenario("cabins2")
    assert [(c.load, c.position, c.speed) for c in s.cabins] == [("force", 40.0, 20.0), ("force", 0.0, 20.0)]
    assert isinstance(s.to_dict()["cabin"], list) and from_dict(s.to_dict()).hash() == s.hash()
    assert s.horizontal_speeds == (20.0, 20.0) and s.cabin_loads == ("force", "force") and s.has_cabin
    with pytest.raises(ScenarioError, match=r"cabin: this part handles one cabin, the scenario has 2") as info:
        _ = s.cabin
    assert "\n" not in str(info.value)
    three = load_scenario("reference", ["cabin.count=3", "cabin.headway=20", "cabin.position=45"])
    assert [c.position for c in three.cabins] == [45.0, 25.0, 5.0]
    assert all(c.load == "oscillator" and c.mass == 400.0 for c in three.cabins)


def test_a_train_of_one_and_an_array_of_one_are_the_one_cabin():
    ref = load_scenario("reference")
    assert load_scenario("reference", ["cabin.count=1"]).hash() == ref.hash()
    data = ref.to_dict()
    data["cabin"] = [data["cabin"]]
    assert from_dict(data).hash() == ref.hash() and from_dict(data).cabin == ref.cabin


def test_overrides_address_a_cabin_by_its_index(tmp_path):
    path = tmp_path / "two.toml"
    path.write_text(TWO)
    s = load_scenario(str(path), ["cabin[1].mass=350.0", "cabin[0].speed=15.0"])
    assert s.cabins[1].mass == 350.0 and s.cabins[0].speed == 15.0
    assert s.with_values(**{"cabin[0].position": 70.0}).cabins[0].position == 70.0


@pytest.mark.parametrize(
    "source, overrides, words",
    [
        ("cabins2", ["cabin.headway=50"], "cabin.headway: 2 cabins 50 m apart make a train 50 m long, longer than"),
        ("cabins2", ["cabin.headway=0"], "cabin.headway: must be a number > 0, got 0"),
        ("cabins2", ["cabin.count=-1"], "cabin.count: must be an integer from 1 to 100, got -1"),
        ("cabins2", ["cabin.count=1000000000", "cabin.headway=1e-9"], "cabin.count: must be an integer from 1 to 100"),
        ("reference", ["cabin.count=2"], "cabin.headway: required with cabin.count = 2"),
        ("cabins2", ["cabin.load=carriage"], 'cabin[0].load: "carriage" cannot be one of several cabins'),
        ("cabins2", ["cabin.load=none"], 'cabin[0].load: "none" cannot be one of several cabins'),
        ("two", ["cabin[1].position=60.0"], "cabin[1].position: cabin[1] starts at the same place as cabin[0]"),
        ("two", ["cabin[1].speed=50.0"], "cabin[1].speed: cabin[1] at 50 m/s reaches cabin[0] at 20 m/s at x = 80 m"),
        ("two", ["cabin[1].position=120"], "cabin[1].position: 120.0 m is outside the span"),
        ("two", ["cabin.mass=500.0"], "cabin is an array of tables; address one as cabin[i]"),
        ("two", ["cabin[2].mass=500.0"], "cabin[2]: cabin has 2 entries"),
        ("two", ["cabin[0].count=2"], "cabin[0].count: unknown key"),
    ],
)
def test_bad_cabins_are_one_line_naming_the_key_exit_2_nothing_written(
    source, overrides, words, tmp_path, refused, no_solving
):
    if source == "two":
        source = str(tmp_path / "two.toml")
        (tmp_path / "two.toml").write_text(TWO)
    err = refused(["galerkin", source, "--static", "--out", str(tmp_path / "out")], overrides)
    assert words in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == (["two.toml"] if source.endswith(".toml") else [])


@pytest.mark.parametrize(
    "overrides, words",
    [
        (["galerkin.solver=modal"], "galerkin.solver: the modal integrator carries one cabin; 2 cabins need"),
        (
            ["cabin.load=mass", "galerkin.residual_flexibility=false"],
            "galerkin.residual_flexibility: several cabins carry the mass load on the tail",
        ),
    ],
)
def test_the_galerkin_run_rules_of_several_cabins_refuse_before_solving(overrides, words, tmp_path, refused):
    err = refused(["galerkin", "cabins2", "--out", str(tmp_path / "out")], overrides)
    assert words in err, err
    assert list(tmp_path.iterdir()) == []


def _dynamic(s, count: int = 2) -> DynamicResult:
    """A stand-in run of ``s`` with ``count`` cabins (zeros, the cabins' forces their weights)."""
    t = np.linspace(0.0, 1.0, 11)
    static = StaticResult(
        "galerkin",
        np.linspace(0, 100, 5),
        np.zeros(5),
        0.0,
        np.zeros(2),
        np.zeros((2, 2)),
        40.0,
        3924.0,
        0.0,
        cabins_x=np.array([40.0, 0.0]),
        cabins_force=np.array([3924.0, 3924.0]),
    )
    cabins = np.zeros((len(t), count, 4))
    cabins[:, :, 0] = [40.0, 0.0] + 20.0 * t[:, None]
    cabins[:, :, 3] = 3924.0
    z = np.zeros_like(t)
    return DynamicResult(
        "galerkin",
        static,
        t,
        cabins[:, 0, 0],
        z,
        z,
        z,
        np.zeros((len(t), 2)),
        cabins[:, 0, 3],
        np.zeros(0),
        np.zeros((len(t), 0)),
        np.zeros(3),
        np.zeros((len(t), 3)),
        0.0,
        beam_angles=np.zeros((len(t), 1)),
        cabins=cabins,
    )


def test_summary_and_validity_read_every_cabin():
    s = load_scenario("cabins2")
    r = _dynamic(s)
    peaks = summary(s, r.static, r, "test")["peaks"]
    assert {"cabin1_x", "cabin2_x", "rope_w_at_cabin1", "cabin2_force"} <= set(peaks) and "cabin_x" not in peaks
    assert json.dumps(summary(s, r.static, r, "test"))
    values = validity.measures(s, r)
    assert values["force"] == pytest.approx(3924.0 / s.rope.tension) and values["speed"] == pytest.approx(
        20.0 / s.wave_speed
    )


def test_the_comparison_has_the_deflection_under_every_cabin_and_ends_with_the_first_near_the_anchor():
    from validation.compare import common_dynamic
    from validation.metrics import checked_window

    s = load_scenario("cabins2")
    a = _dynamic(s)
    a.cabins[:, 0, 0] = np.minimum(a.cabins[:, 0, 0] * 2.0, 100.0)  # cabin 1 at 80 .. 100 m, 2 at 0 .. 20 m
    pair = common_dynamic(a, _dynamic(s), with_rocker=True)
    assert [x.name for x in pair.signals][:2] == ["w under cabin 1", "w under cabin 2"]
    assert pair.under_cabin.name == "w under cabin 1" and pair.cabin_paths.shape == (len(a.t), 2)
    np.testing.assert_array_equal(pair.cabin_x, a.cabins[:, 0, 0])  # the foremost cabin
    keep = checked_window(pair, s.rope.span)
    assert keep.any() and not keep.all() and np.all(a.cabins[keep, 0, 0] <= 95.0)


def test_lift_off_rows_and_warnings_give_every_cabin_position():
    from validation.metrics import liftoff_summary
    from validation.sections.liftoff import _cabins_at, _cabins_words

    r = _dynamic(load_scenario("cabins2"))  # both sheaves unloaded from t = 0, cabins at 40 and 0 m then
    row = liftoff_summary(r)[0]
    assert row["t_min"] == 0.0 and row["cabins_x_min"] == [40.0, 0.0] and row["cabin_x_min"] == 40.0
    assert _cabins_words(row["cabins_x_min"]) == "cabins at 40.00 / 0.00 m"
    assert _cabins_at(r, 1.0) == pytest.approx([60.0, 20.0])
