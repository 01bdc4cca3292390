"""Results outside the models' assumptions are never silent: warnings, and exit 1 past a hard limit."""

import dataclasses
import json

import numpy as np
import pytest
import synthetic

from ropeway_spec.scenario import load_scenario
from ropeway_xcheck.cli import main
from validation import validity
from validation.validity import RULES, assess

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
    assert "rocker angle" in sentence and "3.403" in sentence and "hard limit 0.5" in sentence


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
