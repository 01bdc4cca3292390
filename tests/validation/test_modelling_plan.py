"""The modelling section's load variants: the tail mass over the whole passage on an implicit method."""

from ropeway_spec.scenario import load_scenario
from validation.sections import modelling
from validation.sections.context import Context


def _galerkin_runs(scenario, tmp_path) -> list:
    ctx = Context(scenario, False, tmp_path)
    return [spec.scenario for spec in modelling.plan(ctx) if spec.model == "galerkin"]


def test_an_explicit_scenario_runs_its_mass_variant_on_lsoda_until_the_anchor(tmp_path):
    # battery4 (DOP853): the tail mass's law stiffens as R -> 0 at the anchor and the explicit
    # method stopped 2 ms before the end. The variant's own runs gate the mass (the multibody mass on
    # its tie); without the tie a gate run at twice the elements stops before the anchor on DOP853.
    runs = _galerkin_runs(load_scenario("battery4"), tmp_path)
    mass = [s for s in runs if s.cabin.load == "mass"]
    assert [(s.galerkin.solver, s.simulation.duration) for s in mass] == [("LSODA", 5.0)]
    assert all(s.galerkin.solver == "DOP853" for s in runs if s.cabin.load != "mass")
    untied = _galerkin_runs(load_scenario("battery4", ["mbs.kink_compliance=false"]), tmp_path)
    mass = [s for s in untied if s.cabin.load == "mass"]
    whole = [s for s in mass if s.simulation.duration == 5.0]
    gate = [s for s in mass if s.simulation.duration < 5.0]
    assert [s.galerkin.solver for s in whole] == ["LSODA"] and [s.galerkin.solver for s in gate] == ["DOP853"]


def test_the_modal_and_implicit_scenarios_keep_their_solver(tmp_path):
    for name, solver in (("reference", "modal"), ("battery4", "LSODA")):
        scenario = load_scenario(name, [f"galerkin.solver={solver}"] if name == "battery4" else [])
        assert {s.galerkin.solver for s in _galerkin_runs(scenario, tmp_path)} == {solver}


def test_a_run_whose_cabins_stay_off_the_anchor_keeps_its_explicit_method(tmp_path):
    # The line (DOP853): no cabin reaches the right anchor in 20 s (cabin 1 ends at 369 m of 440), so the
    # mass variant has no stiff end and keeps DOP853 (LSODA took 224 s against 16 s there, the two within
    # 0.007 % of every filtered roller peak).
    runs = _galerkin_runs(load_scenario("line"), tmp_path)
    assert {s.galerkin.solver for s in runs if s.cabins[0].load == "mass"} == {"DOP853"}
