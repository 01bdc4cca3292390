"""The cable-way cabin: both formulations against each other, the seed's findings,
the parameter boundary and the ``ropeway cableway`` command."""

import json
import math

import numpy as np
import pytest

from cableway import section as cv
from cableway.command import run_study, solve
from cableway.params import STUDY_NAMES, from_dict, load_cableway, study
from cableway.result import CablewayResult
from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import load_scenario
from ropeway_xcheck.cli import main
from validation.sections.context import Context


@pytest.fixture(scope="module")
def strict():
    return load_cableway().replace(**cv.STRICT)


@pytest.mark.parametrize("alpha", [35.0, 70.0])
def test_the_two_formulations_agree_over_8_s_at_strict_tolerances(strict, alpha):
    # The limits: 1e-4 m and 1e-2 deg. The ode model at rtol 1e-10 is
    # exact for this purpose; the mbs error is its O(h^2) step error, measured
    # at h = 0.5 ms: 8e-6 m / 1.3e-4 deg (35 deg), 5.2e-5 m / 2.3e-4 deg (70 deg,
    # the worst case of all studies).
    cw = strict.replace(alpha=alpha)
    ode, mbs = solve(cw, "ode"), solve(cw, "mbs")
    checks = cv.agreement("mbs vs ode", mbs, ode, cv.AGREE_M, cv.AGREE_DEG, "test")
    assert all(c.passed for c in checks), [(c.name, c.difference) for c in checks]
    assert np.max(np.abs(mbs.excursion - ode.excursion)) < 1e-4


def test_agreement_checks_fail_on_a_known_difference(strict):
    ode = solve(strict.replace(duration=1.0), "ode")
    shifted = CablewayResult(
        "mbs", ode.t, ode.s + 2e-4, ode.u, ode.beta_deg + 0.005, ode.excursion + 2e-4, ode.energy, 0.0
    )
    s, u, beta = cv.agreement("shifted", shifted, ode, 1e-4, 1e-2, "test")
    assert (s.passed, u.passed, beta.passed) == (False, True, True)
    assert s.difference == pytest.approx(2e-4) and beta.difference == pytest.approx(0.005)
    assert cv.at_most("x", "m", 2.0, 1.0, "t").passed is False and cv.at_most("x", "m", 1.0, 2.0, "t").passed


@pytest.fixture(scope="module")
def studies():
    base = load_cableway()
    return {name: run_study(study(name, base), "ode") for name in ("m3", "cf", "Dbeta20", "Dbeta70", "alpha")}


def test_a_heavier_cabin_swings_more_with_the_same_period(studies):
    # m3 = 300 / 450 / 600 kg with I3 = m3 x 1 m^2: RMS of beta over 8 s grows
    # (measured 10.6 / 12.6 / 14.1 deg); the swing period (twice the mean spacing
    # of beta's zero crossings) stays within 2 % (measured 3.215 / 3.221 s: the
    # compound pendulum's sqrt((I3 + m3 l^2) / (m3 g l)) does not depend on m3).
    rms = [cv.swing_rms(r) for r in studies["m3"]]
    periods = [cv.swing_period(r) for r in studies["m3"]]
    assert rms[0] < rms[1] < rms[2]
    assert periods[2] == pytest.approx(periods[0], rel=cv.PERIOD_REL)
    pendulum = 2 * math.pi * math.sqrt((1.0 + 2.0**2) / (9.81 * 2.0))
    assert periods[0] == pytest.approx(pendulum, rel=0.05)  # coupling to trolley and bearing shifts it a little


def test_a_stiffer_suspension_shrinks_the_bearing_excursion(studies):
    # max |u - u(0)| for cf = 1e4 / 3e4 / 5e4 N/m: measured 0.239 / 0.159 / 0.119 m.
    amplitude = [cv.bearing_amplitude(r) for r in studies["cf"]]
    assert amplitude[0] > amplitude[1] > amplitude[2]


@pytest.mark.parametrize("name", ["Dbeta20", "Dbeta70"])
def test_a_larger_rotational_damper_makes_the_swing_decay_faster(studies, name):
    # max |beta| over 4..8 s over max |beta| over 0..4 s, Dbeta = 800 / 2300 /
    # 3800 N m s: measured 0.409 / 0.072 / 0.006 (20 deg), 0.515 / 0.308 / 0.306 (70 deg).
    decay = [cv.swing_decay(r) for r in studies[name]]
    assert decay[0] > decay[1] > decay[2]


def test_at_a_steep_slope_the_swing_couples_weakly_to_the_trolley(studies):
    # The same damper change (800 -> 3800 N m s) moves the trolley's excursion
    # by 0.24 of its amplitude at 20 deg, 0.12 at 70 deg; the swing per trolley
    # excursion falls with the slope (measured 183 / 120 / 47 deg/m).
    at_20 = cv.damper_influence(studies["Dbeta20"][0], studies["Dbeta20"][2])
    at_70 = cv.damper_influence(studies["Dbeta70"][0], studies["Dbeta70"][2])
    assert at_70 < 0.75 * at_20
    ratio = [cv.swing_per_trolley(r) for r in studies["alpha"]]
    assert ratio[0] > ratio[1] > ratio[2]


def test_parameters_load_from_a_toml_table_and_i3_does_not_follow_m3(tmp_path):
    path = tmp_path / "cw.toml"
    path.write_text("[cableway]\nm3 = 450.0\nalpha = 20\n")
    cw = load_cableway(path, ["cableway.d=1500"])
    assert (cw.m3, cw.I3, cw.alpha, cw.d) == (450.0, 300.0, 20.0, 1500.0)
    assert cw.hash() != load_cableway().hash() and from_dict({"cableway": cw.to_dict()}).hash() == cw.hash()
    assert cw.s0 == pytest.approx(-(50 + 10 + 450) * 9.81 * math.sin(math.radians(20)) / 5e4)


def test_the_m3_study_sets_i3_with_m3_and_every_study_builds_for_both_models():
    assert [(c.cableway.m3, c.cableway.I3) for c in study("m3", load_cableway()).cases] == [
        (300.0, 300.0),
        (450.0, 450.0),
        (600.0, 600.0),
    ]
    for name in STUDY_NAMES:
        for model in ("ode", "mbs"):
            assert study(name, load_cableway(), model).cases


@pytest.mark.parametrize(
    "overrides, fragment",
    [
        (["cableway.m3=-5"], "cableway.m3: must be > 0"),
        (["cableway.colour=1"], "cableway.colour: unknown key"),
        (["cableway.alpha='steep'"], "cableway.alpha: expected a number"),
        (["cableway.ode_solver=ode45"], "cableway.ode_solver: must be one of"),
        (["rope.span=3"], "rope: unknown key"),
    ],
)
def test_bad_parameters_name_the_key_on_one_line(overrides, fragment):
    with pytest.raises(ScenarioError) as info:
        load_cableway(None, overrides)
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_cli_run_writes_timeseries_and_summary(tmp_path):
    out = tmp_path / "run"
    assert main(["cableway", "--model", "mbs", "--set", "cableway.duration=1", "--out", str(out)]) == 0
    lines = (out / "timeseries.csv").read_text().splitlines()
    assert lines[0] == "t,s,u,beta_deg,excursion" and len(lines) == 1 + 101
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == "mbs" and summary["parameters"]["duration"] == 1.0
    assert summary["parameters_hash"] == load_cableway(None, ["cableway.duration=1"]).hash()
    assert set(summary["extremes"]) == {"s", "u", "beta_deg", "excursion"} and "versions" in summary
    table = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert summary["extremes"]["beta_deg"]["max"] == pytest.approx(table[:, 3].max())


@pytest.mark.parametrize(
    "argv",
    [
        ["cableway", "--set", "cableway.cf=0"],
        ["cableway", "--set", "cableway.bogus=1"],
        ["cableway", "--study", "nope"],
    ],
)
def test_cli_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, argv):
    out = tmp_path / "bad"
    assert main([*argv, "--out", str(out)]) == 2
    assert not out.exists() and list(tmp_path.iterdir()) == []
    assert capsys.readouterr().err.count("\n") == 1


def _section(out, quick):
    return cv.build(Context(load_scenario("reference"), quick, out))


@pytest.mark.slow  # 45-120 s: keeps the default suite under 10 min; CI runs it with the full section
def test_the_report_section_in_quick_mode(tmp_path):
    section = _section(tmp_path, quick=True)
    assert section.checks and all(c.passed for c in section.checks), [c.name for c in section.checks if not c.passed]
    assert {c.section for c in section.checks} == {"cableway"}
    pngs = sorted((tmp_path / "figures").glob("*.png"))
    assert pngs and all(png.with_suffix(".csv").exists() for png in pngs)
    for figure in section.figures:
        assert (tmp_path / figure.png).exists() and (tmp_path / figure.csv).exists()
        assert figure.png.parent.as_posix() == "figures"
        assert figure.png.as_posix() not in section.intro  # a figure the text shows in place is not repeated
    for key in ("m3", "cf", "Dbeta20", "Dbeta70", "alpha"):
        assert f"figures/{cv.FIGURES[key]}.png" in section.intro


@pytest.mark.slow
def test_the_report_section_in_full(tmp_path):
    section = _section(tmp_path, quick=False)
    failed = [(c.name, c.difference, c.tolerance) for c in section.checks if not c.passed]
    assert not failed
    assert sum("mbs vs ode" in c.name for c in section.checks) == 3 * (1 + 21)
