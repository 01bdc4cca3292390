import sys
from pathlib import Path

import pytest

# Test helpers (synthetic results, the quasi-static stand-in models) live beside the tests.
HERE = Path(__file__).resolve().parent
for folder in (HERE, HERE / "fake_models"):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))


@pytest.fixture(scope="session")
def validate_out(tmp_path_factory):
    """The output folder of the slow tests' ``ropeway validate`` of the reference scenario."""
    return tmp_path_factory.mktemp("validate") / "reference"


@pytest.fixture(scope="session")
def run_cache_dir(validate_out):
    """One run cache for the slow tests of a session, the validation's own (``out/cache``): the reference
    validation and the convergence studies run the same runs (same keys), so each is solved once."""
    cache = validate_out / "cache"
    cache.mkdir(parents=True, exist_ok=True)
    return cache


@pytest.fixture(scope="session")
def reference_validation(validate_out, run_cache_dir):
    """``ropeway validate`` of the reference scenario with both real models (and the cable way's section),
    run once as a command: (the finished process, its output folder). About 7 min on 2 busy cores."""
    import subprocess

    proc = subprocess.run(
        [sys.executable, "-m", "ropeway_xcheck.cli", "validate", "--out", str(validate_out)],
        capture_output=True,
        text=True,
        timeout=3000,
    )
    return proc, validate_out


@pytest.fixture(scope="session")
def fake_report(tmp_path_factory):
    """The whole validation report (every section, figures drawn) of 0.4 s of the reference scenario by the
    stand-in models, --quick, built once a session: the report tests and the browser tests read it."""
    from fake_core import stand_in_families

    from ropeway_spec.scenario import load_scenario
    from validation.api import validate

    scenario = load_scenario("reference").with_values(**{"simulation.duration": 0.4})
    with stand_in_families():
        return validate(
            scenario, tmp_path_factory.mktemp("fake_report") / "out", True, "ropeway validate --quick", n_workers=1
        )


@pytest.fixture
def no_solving(monkeypatch):
    """Any solve fails the test: refusals must come before it."""
    import validation.api

    def solve(*args, **kwargs):
        raise AssertionError("the solver was reached")

    for name in ("run", "run_static", "execute"):
        monkeypatch.setattr(validation.api, name, solve)


@pytest.fixture
def refused(capsys):
    """Run the command line ``argv`` with each of ``overrides`` as a --set; assert exit 2 and one line on
    stderr; return that line."""

    def run(argv: list[str], overrides) -> str:
        from ropeway_xcheck.cli import main

        args = [*argv]
        for item in overrides:
            args += ["--set", item]
        assert main(args) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1, err
        return err

    return run
