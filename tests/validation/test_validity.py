"""Results outside the models' assumptions are never silent: warnings, and exit 1 past a hard limit."""

import dataclasses
import json

import numpy as np
import pytest
import synthetic

from ropeway_spec.scenario import load_scenario
from ropeway_xcheck.cli import main
from validation import validity
from validation.validity import RULES, assess, line_angles

REFERENCE = load_scenario("reference")


def _rules(findings):
    return {f.rule: f.hard for f in findings}


def test_every_rule_states_a_reason_and_ordered_limits():
    for rule in RULES.values():
        assert len(rule.reason) > 40 and (rule.hard is None or rule.hard > rule.warn > 0)


def test_a_result_inside_every_assumption_has_no_finding():
    assert assess(REFERENCE, synthetic.static(model="galerkin")) == []
    assert assess(REFERENCE, synthetic.dynamic(model="mbs")) == []


def test_a_rocker_turned_over_and_multi_meganewton_forces_are_past_the_hard_limits():
    run = synthetic.dynamic(model="mbs")
    turned = dataclasses.replace(
        run, rocker_angle=np.linspace(0.0, np.radians(195.0), len(run.t)), cabin_force=np.full(len(run.t), 3.0e6)
    )
    found = _rules(assess(REFERENCE, turned))
    assert found["rocker"] and found["force"]
    sentence = [f for f in assess(REFERENCE, turned) if f.rule == "rocker"][0].sentence()
    assert "beam angle against the line over its tower" in sentence and "3.403" in sentence
    assert "hard limit 0.5" in sentence


def test_beam_angles_are_measured_from_the_line_over_their_tower():
    # the reference rocker stands on a level span (alpha 0); the line's batteries lie along a climbing rope
    assert line_angles(REFERENCE).tolist() == [0.0]
    line = load_scenario("line")
    alpha = line_angles(line)
    assert len(alpha) == line.beam_count == 13 and np.all((alpha > 0.05) & (alpha < 0.2))
    assert len(set(alpha[:3])) == 1 and alpha[3] != alpha[0]  # one angle per tower: 3, 7 and 3 beams
    run = synthetic.static(model="galerkin")
    along = dataclasses.replace(run, beam_angles=alpha + 0.05, rocker_angle=float("nan"))
    assert "rocker" not in _rules(assess(line, along))  # 0.1-0.25 rad from level, within 0.1 of the line
    across = dataclasses.replace(run, beam_angles=alpha + 0.15, rocker_angle=float("nan"))
    assert _rules(assess(line, across))["rocker"] is False  # a warning, not a hard finding


def test_steep_sag_and_deep_penetration_are_graded():
    shallow = synthetic.static(scale=3.0 * 100 / 50 / np.pi, model="galerkin")  # sag 0.95 m: fine
    assert "sag" not in _rules(assess(REFERENCE, shallow))
    sagging = synthetic.static(scale=10.0, forces=(400.0, 400.0), model="galerkin")  # 5 m sag, slope 0.157
    assert _rules(assess(REFERENCE, sagging)) == {"sag": False, "slope": False}
    pressed = synthetic.static(forces=(1.5e5, 1.0e3), model="galerkin")  # 0.15 m into a 0.25 m sheave
    found = _rules(assess(REFERENCE, pressed))
    assert found["penetration"] is False and found["force"] is False


def test_a_cabin_above_half_the_wave_speed_is_always_worth_a_warning():
    fast = REFERENCE.with_values(**{"cabin.speed": 0.6 * REFERENCE.wave_speed})
    found = assess(fast, synthetic.static(model="galerkin"))
    assert [(f.rule, f.hard) for f in found] == [("speed", False)]
    assert "cabin speed against the wave speed" in found[0].sentence() and "0.6" in found[0].sentence()


def test_the_command_line_prints_warnings_and_writes_them_to_the_summary(tmp_path, capsys):
    out = tmp_path / "w"
    fast = ["--set", f"cabin.speed={0.6 * REFERENCE.wave_speed:.6g}"]
    assert main(["galerkin", "level1", "--static", "--no-figures", *fast, "--out", str(out)]) == 0
    warnings = json.loads((out / "summary.json").read_text())["warnings"]
    assert len(warnings) == 1 and "cabin speed" in warnings[0]
    assert "WARNING galerkin static: cabin speed" in capsys.readouterr().err
    plain = tmp_path / "p"
    assert main(["galerkin", "level1", "--static", "--no-figures", "--out", str(plain)]) == 0
    assert json.loads((plain / "summary.json").read_text())["warnings"] == []


def test_a_68_m_sag_on_a_100_m_span_ends_with_exit_1_and_the_sentence(tmp_path, capsys):
    out = tmp_path / "sag"
    argv = [
        "galerkin",
        "level1",
        "--static",
        "--no-figures",
        "--set",
        "rope.tension=1000",
        "--set",
        "cabin.speed=0",
        "--out",
        str(out),
    ]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "sag-to-span ratio is 0.68" in err and "hard limit 0.125" in err and "Traceback" not in err
    assert not out.exists()


def test_validity_warnings_are_on_the_reports_first_page(tmp_path, monkeypatch):
    from validation import report

    meta = report.ReportMeta("t", "c", "now", {}, [], validity=["galerkin static: sag-to-span ratio is 0.05"])
    html = report.html_report(tmp_path, [], meta)
    md = report.markdown([], meta)
    assert html.index("sag-to-span ratio is 0.05") < html.index("Summary of checks")
    assert md.index("sag-to-span ratio is 0.05") < md.index("Summary of checks")
    assert report.metrics_json([], meta)["warnings"] == ["galerkin static: sag-to-span ratio is 0.05"]


def test_the_rules_read_results_and_the_scenario_only():
    # the comparison layer owns the rules; no model imports them
    import ast
    from pathlib import Path

    tree = ast.parse(Path(validity.__file__).read_text())
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert {m for m in imported if m and m.split(".")[0] in ("galerkin", "mbs_ropeway")} == set()


@pytest.mark.parametrize("name", ["level1", "level3", "liftoff", "reference"])
def test_the_builtin_statics_are_inside_every_assumption(name):
    from validation.api import run_static

    scenario = load_scenario(name)
    assert assess(scenario, run_static("galerkin", scenario)) == []


def _carriage_over_ground(ground: float):
    base = load_scenario("carriage")
    return base.with_values(**{"support.ground_height": ground}), base


def test_a_hanger_reaching_below_the_ground_at_a_tower_is_a_warning_only():
    _, base = _carriage_over_ground(-100.0)
    cab, g = base.cabin, base.simulation.gravity
    plumb = cab.bearing_offset + (cab.bearing_mass + cab.mass) * g / cab.bearing_stiffness + cab.hanger_length
    result = synthetic.static(model="galerkin")
    top = float(np.interp(base.support.pivot[0], result.x, result.w))  # the rope's height at the tower
    clear, short = (_carriage_over_ground(top - plumb - d)[0] for d in (0.05, -0.05))
    assert "hanger" not in _rules(assess(clear, result))
    found = [f for f in assess(short, result) if f.rule == "hanger"]
    assert len(found) == 1 and not found[0].hard
    assert "ground" in found[0].sentence() and found[0].value == pytest.approx(plumb / (plumb - 0.05))
    # in the run: a swing lifts the cabin (cos beta), the bearing's deflection lowers it, only near the tower
    run = synthetic.dynamic(model="mbs")
    n = len(run.t)
    pivot = base.support.pivot[0]
    swing = np.where(np.abs(run.cabin_x - pivot) < 10.0, 0.3, 0.0)  # swinging over the whole passage
    extra = {"cabin_bearing_deflection": np.full(n, 0.05), "cabin_swing_angle": swing}
    moving = dataclasses.replace(run, cabin_y=np.interp(run.cabin_x, run.map_x, run.map_w[0]), extra=extra)
    top = float(np.interp(pivot, run.map_x, run.map_w[0]))
    depth = cab.bearing_offset + 0.05 + cab.hanger_length * np.cos(0.3)
    lifted = _carriage_over_ground(top - depth - 0.01)[0]
    assert "hanger" not in _rules(assess(lifted, moving))  # the plumb cabin would be below: the swing lifts it
    assert _rules(assess(_carriage_over_ground(top - depth + 0.01)[0], moving)) == {"hanger": False}


def test_the_ground_must_lie_below_the_tower():
    with pytest.raises(Exception, match="support.ground_height: 5.0 m is not below the tower's sheaves"):
        _carriage_over_ground(5.0)
