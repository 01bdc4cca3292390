"""Sections that need no run of the scenario (the cable way) are built in a process of their own."""

import os

import pytest

from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import load_scenario
from validation.api import built_aside

PROBE = """
import os
from ropeway_spec.errors import ScenarioError
from validation.sections import Section

SCENARIO_FREE = True

def build(ctx):
    if ctx.quick:
        raise ScenarioError("probe: refused")
    (ctx.fig_dir).mkdir(parents=True, exist_ok=True)
    (ctx.fig_dir / "probe.txt").write_text("written")
    return Section("probe", "probe", intro=str(os.getpid()))
"""


@pytest.fixture
def probe(tmp_path, monkeypatch):
    folder = tmp_path / "modules"
    folder.mkdir()
    (folder / "aside_probe.py").write_text(PROBE)
    monkeypatch.syspath_prepend(str(folder))  # the spawned process starts with this sys.path
    import aside_probe

    return aside_probe


def test_a_scenario_free_section_is_built_in_another_process(probe, tmp_path):
    out = tmp_path / "out"
    with built_aside([probe], load_scenario("reference"), False, out, 2) as pending:
        section = pending["aside_probe"].result()
    assert int(section.intro) != os.getpid()
    assert (out / "figures" / "probe.txt").read_text() == "written"  # its files land in the report folder


def test_its_error_comes_back_as_itself_and_one_worker_builds_nothing_aside(probe, tmp_path):
    with built_aside([probe], load_scenario("reference"), True, tmp_path, 2) as pending:
        with pytest.raises(ScenarioError, match="probe: refused"):
            pending["aside_probe"].result()
    with built_aside([probe], load_scenario("reference"), False, tmp_path, 1) as pending:
        assert pending == {}
