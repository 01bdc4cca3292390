"""The command line against a hostile user: file-system faults, sizes, signals, the smaller input rules.

Every refusal is exit 2 with one line naming the key or path, found before
any solving (the solver entry point is replaced by one that fails the test),
and nothing is written.
"""

import json
import os
import resource
import signal
import subprocess
import sys
import time

import pytest

from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import check_run, load_scenario
from ropeway_xcheck.cli import main


@pytest.fixture
def no_solving(monkeypatch):
    """Any solve fails the test: refusals must come before it."""
    import validation.api

    def solve(*args, **kwargs):
        raise AssertionError("the solver was reached")

    monkeypatch.setattr(validation.api, "run", solve)
    monkeypatch.setattr(validation.api, "run_static", solve)
    monkeypatch.setattr(validation.api, "execute", solve)  # validate's runs
    import cableway.command

    monkeypatch.setattr(cableway.command, "solve", solve)
    monkeypatch.setattr(cableway.command, "run_study", solve)


def _refused(capsys, argv, words, tmp_path):
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written
    return err


@pytest.mark.parametrize("command", [["galerkin"], ["mbs"], ["validate"], ["cableway"]])
def test_file_system_faults_of_the_input_file(tmp_path, capsys, no_solving, command):
    binary = tmp_path / "latin1.toml"
    binary.write_bytes(b'[rope]\nname = "Seilbahn \xfc"\n')
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    out = str(tmp_path / "out")
    assert str(binary) in _refused(capsys, [*command, str(binary), "--out", out], "not UTF-8", tmp_path)
    assert str(folder) in _refused(capsys, [*command, str(folder), "--out", out], "is a directory", tmp_path)


def test_an_unreadable_file_is_bad_input(tmp_path, capsys, no_solving, monkeypatch):
    # Tests may run as root (permission bits ignored): the read itself is made to fail.
    from ropeway_spec import tomlio

    locked = tmp_path / "locked.toml"
    locked.write_text("[rope]\n")

    def denied(path, mode="r"):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(tomlio, "open", denied, raising=False)
    err = _refused(capsys, ["galerkin", str(locked), "--out", str(tmp_path / "o")], "not readable", tmp_path)
    assert str(locked) in err


@pytest.mark.parametrize("command", [["galerkin", "level1"], ["mbs", "level1"], ["validate", "level1"], ["cableway"]])
def test_out_that_is_a_file_or_below_one(tmp_path, capsys, no_solving, command):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    _refused(capsys, [*command, "--out", str(blocker)], "exists and is not a directory", tmp_path)
    _refused(capsys, [*command, "--out", str(blocker / "run")], "is not a directory", tmp_path)


def test_out_in_a_read_only_folder(tmp_path, capsys, no_solving, monkeypatch):
    from validation import outputs

    real = os.access
    monkeypatch.setattr(outputs.os, "access", lambda p, m: False if str(p) == str(tmp_path) else real(p, m))
    _refused(capsys, ["galerkin", "level1", "--out", str(tmp_path / "run")], "is not writable", tmp_path)


@pytest.mark.parametrize(
    "argv, words",
    [
        (["galerkin", "--set", "galerkin.modes=100000"], "galerkin.modes"),
        (["galerkin", "--static", "--set", "galerkin.modes=10000000"], "galerkin.modes"),
        (["mbs", "--set", "mbs.elements=10000000"], "mbs.elements"),
        (["galerkin", "--set", "simulation.duration=1e9"], "simulation.duration/galerkin.step"),
        (["mbs", "--set", "simulation.duration=1e5"], "simulation.duration/mbs.step"),
        (
            ["galerkin", "--set", "simulation.output_step=1e-9", "--set", "galerkin.solver='RK45'"],
            "simulation.duration/output_step",
        ),
        (["galerkin", "--set", "output.map_points=100000000"], "output.map_points"),
        (["validate", "--set", "galerkin.modes=100000"], "galerkin.modes"),
        (["cableway", "--set", "cableway.duration=1e9"], "cableway.duration/output_step"),
        (["cableway", "--model", "mbs", "--set", "cableway.mbs_step=1e-9"], "cableway.duration/mbs_step"),
    ],
)
def test_an_oversized_run_is_refused_in_under_a_second(tmp_path, capsys, no_solving, argv, words):
    start = time.perf_counter()
    err = _refused(capsys, [*argv, "--out", str(tmp_path / "o")], words, tmp_path)
    assert time.perf_counter() - start < 1.0
    assert "--allow-large" in err and "above the limit" in err


@pytest.mark.parametrize(
    "argv",
    [
        ["galerkin", "--set", "galerkin.modes=100000"],
        ["mbs", "--set", "mbs.elements=10000000"],
        ["validate", "--set", "simulation.duration=1e9"],
        ["cableway", "--set", "cableway.duration=1e9"],
    ],
)
def test_a_fresh_command_refuses_an_oversized_run_within_a_second_of_cpu(tmp_path, argv):
    # CPU time, not wall time: the machine is shared; a fresh process shows what the refusal imports
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run(
        [sys.executable, "-m", "ropeway_xcheck.cli", *argv, "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    assert proc.returncode == 2 and "above the limit" in proc.stderr, proc.stderr
    assert cpu < 1.0, f"{cpu:.2f} s of CPU to refuse"
    assert list(tmp_path.iterdir()) == []


def test_allow_large_lifts_the_size_limits_only():
    big = load_scenario("reference", ["galerkin.modes=100000"])
    with pytest.raises(ScenarioError, match="GiB of memory"):
        check_run(big, "galerkin")
    check_run(big, "galerkin", allow_large=True)
    check_run(load_scenario("reference"), "galerkin")  # the defaults are far below the limits
    check_run(load_scenario("reference"), "mbs")
    with pytest.raises(ScenarioError, match="mbs.step"):  # a run rule is not a size
        check_run(load_scenario("reference", ["mbs.step=3e-3"]), "mbs", allow_large=True)


def test_the_multibody_step_rule_applies_to_multibody_runs_only(tmp_path, capsys):
    out = tmp_path / "g"
    assert main(["galerkin", "level1", "--static", "--no-figures", "--set", "mbs.step=3e-3", "--out", str(out)]) == 0
    assert (out / "summary.json").exists()
    capsys.readouterr()
    for command in (["mbs", "level1", "--static"], ["validate", "level1"]):
        _refused(
            capsys, [*command, "--set", "mbs.step=3e-3", "--out", str(tmp_path / "m")], "mbs.step: 0.003 s", tmp_path
        )


@pytest.mark.parametrize("name", ["../../x", "a/b", "..\\\\x", "tab\\tname", ""])
def test_a_scenario_name_that_is_not_one_folder_name_part_is_refused(tmp_path, capsys, monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    scenario = tmp_path / "s.toml"
    scenario.write_text(f'name = "{name}"\n')
    _refused(capsys, ["galerkin", str(scenario), "--static"], "name:", tmp_path)
    assert not (tmp_path / "results").exists() and not (tmp_path.parent / "x").exists()


@pytest.mark.parametrize(
    "overrides, words",
    [
        (["support.sheave_x=[50.0, 50.3]"], "support.sheave_x: sheaves 0 and 1 overlap"),
        (["support.sheave_x=[50.0, 51.0]", "support.sheave_radius=0.6"], "sheaves 0 and 1 overlap"),
    ],
)
def test_overlapping_sheaves_are_refused(overrides, words):
    with pytest.raises(ScenarioError, match=words):
        load_scenario("level1", overrides)
    load_scenario("level1", ["support.sheave_x=[50.0, 50.5]"])  # touching is allowed


def test_a_rocker_with_half_spacing_below_the_sheave_radius_is_refused():
    with pytest.raises(ScenarioError, match="support.half_spacing: 0.2 m is below the sheave radius 0.25 m"):
        load_scenario("reference", ["support.half_spacing=0.2"])
    load_scenario("reference", ["support.half_spacing=0.25"])


def test_cableway_takes_a_toml_file(tmp_path, capsys):
    params = tmp_path / "heavy.toml"
    params.write_text("[cableway]\nm3 = 450.0\nduration = 0.5\n")
    out = tmp_path / "c"
    assert main(["cableway", str(params), "--set", "cableway.m1=55", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["parameters"]["m3"] == 450.0 and summary["parameters"]["m1"] == 55.0
    capsys.readouterr()
    params.write_text("[cableway]\nm9 = 1\n")
    _refused(capsys, ["cableway", str(params), "--out", str(tmp_path / "d")], "cableway.m9: unknown key", tmp_path)


@pytest.mark.parametrize("number, code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129), (signal.SIGINT, 130)])
def test_a_signal_while_the_outputs_are_staged_cleans_up(tmp_path, capsys, monkeypatch, number, code):
    from validation import outputs

    real = outputs.write_json

    def write_then_signal(path, data):
        real(path, data)  # a partial static.json in the stage, then the signal arrives
        os.kill(os.getpid(), number)
        time.sleep(0.5)  # the handler runs here
        raise AssertionError("the signal did not end the run")

    monkeypatch.setattr(outputs, "write_json", write_then_signal)
    out = tmp_path / "deep" / "run"
    before = signal.getsignal(number)
    assert main(["galerkin", "level1", "--static", "--no-figures", "--out", str(out)]) == code
    assert signal.Signals(number).name in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # no stage, no parents
    assert signal.getsignal(number) == before  # the handlers are the caller's again


#: The child imports everything first and says so: the signal then arrives inside the solve, not the imports.
READY = (
    "import sys, ropeway_xcheck.cli as c, validation.api, {module}; print('ready', flush=True); "
    "sys.exit(c.main(sys.argv[1:]))"
)


#: Settings that keep a 60 s run solving well past the signal 3 s in: the compiled Galerkin steps
#: finish 60 s in about 2 s, the numpy ones in 15-25 s.
SLOW_ENOUGH = {"galerkin": ["--set", "galerkin.kernel=numpy"], "mbs": []}


@pytest.mark.parametrize(
    "model, module, number, code",
    [
        ("galerkin", "galerkin.model", signal.SIGTERM, 143),
        ("galerkin", "galerkin.model", signal.SIGINT, 130),
        ("mbs", "mbs_ropeway.model", signal.SIGTERM, 143),
        ("mbs", "mbs_ropeway.model", signal.SIGINT, 130),
    ],
)
def test_a_killed_run_exits_128_plus_the_signal_and_leaves_nothing(tmp_path, model, module, number, code):
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-c",
            READY.format(module=module),
            model,
            "--no-figures",
            "--set",
            "simulation.duration=60",
            *SLOW_ENOUGH[model],
            "--out",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(3.0)  # inside the solve
    proc.send_signal(number)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_a_solver_ending_on_sigterm_with_its_status_is_exit_143(tmp_path, capsys, monkeypatch):
    import validation.api

    def stopped(*args, **kwargs):
        raise SystemExit(128 + signal.SIGTERM)  # how a solver loop that caught SIGTERM ends

    monkeypatch.setattr(validation.api, "run", stopped)
    assert main(["mbs", "level1", "--no-figures", "--out", str(tmp_path / "o")]) == 143
    assert "SIGTERM" in capsys.readouterr().err and list(tmp_path.iterdir()) == []
