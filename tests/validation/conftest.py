import sys
from pathlib import Path

import pytest

# Test helpers (synthetic results, the quasi-static stand-in models) live beside the tests.
HERE = Path(__file__).resolve().parent
for folder in (HERE, HERE / "fake_models"):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))


@pytest.fixture(scope="session")
def run_cache_dir(tmp_path_factory):
    """One run cache for the slow tests of a session: the reference validation and the convergence studies
    run the same runs (same keys), so each is solved once per session."""
    return tmp_path_factory.mktemp("run-cache")


@pytest.fixture(scope="session")
def reference_report(tmp_path_factory, run_cache_dir):
    """The full validation of the reference scenario with both real models, with the sections ``ropeway
    validate`` adds (the cable way), about 7 min on 2 busy cores."""
    from cableway import section as cableway_section
    from ropeway_spec.scenario import load_scenario
    from validation.api import validate

    out = tmp_path_factory.mktemp("validate") / "reference"
    return validate(
        load_scenario("reference"),
        out,
        command_line="pytest",
        cache_dir=run_cache_dir,
        extra_sections=(cableway_section,),
        n_workers=2,
    )
