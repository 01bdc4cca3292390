"""The exact modelling difference of the static comparison (validation.metrics.StaticGap).

The multibody cable runs over frictionless rollers: its horizontal tension steps by F t at every roller and
cabin and it reports each roller's force along the rope's normal, where the issues' string keeps S and the
Galerkin model reports the vertical component. The static section compares the multibody values less that
difference, computed from the two exact polygons; these tests hold that the difference is what separates the
two formulations (the line's rollers: raw up to 2.3 %, less the gap within 0.7 %), and that the checks use it.
"""

import dataclasses

import numpy as np
import pytest
import synthetic

from galerkin.model import solve_static as galerkin_static
from mbs_ropeway.model import solve_static as mbs_static
from ropeway_spec.scenario import load_scenario
from validation import metrics


def _differences(name: str, overrides=()) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(raw, less the gap) of every roller force, relative to its load as the static checks take it, and the
    same of every beam angle relative to the largest."""
    s = load_scenario(name, list(overrides))
    a, b, gap = galerkin_static(s), mbs_static(s), metrics.static_model_gap(s)
    assert gap is not None
    total = max(float(np.sum(a.sheave_forces)), float(np.sum(b.sheave_forces)))
    scale = np.array([metrics.sheave_scale(fa, fb, total) for fa, fb in zip(a.sheave_forces, b.sheave_forces)])
    largest = max(np.max(np.abs(a.beam_angles)), np.max(np.abs(b.beam_angles)))
    return (
        (b.sheave_forces - a.sheave_forces) / scale,
        (b.sheave_forces - gap.forces - a.sheave_forces) / scale,
        (b.beam_angles - a.beam_angles) / largest,
        (b.beam_angles - gap.angles - a.beam_angles) / largest,
    )


def test_the_line_rollers_differ_by_the_stepped_tension_and_agree_less_it():
    # The string of the issue (S throughout), measured: raw -0.34 .. -2.28 % (each battery's last roller the
    # most), less the gap -0.64 .. +0.20 % (tower 3 the counterweight end's 0.40 m, tests/validation/test_line.py);
    # beam angles raw 0.48 %, less it 0.20 %
    raw, net, raw_angles, net_angles = _differences("line", ["galerkin.horizontal_tension=constant"])
    assert np.max(np.abs(raw)) > 0.02  # the raw difference is past the 1 % static gate
    assert np.max(np.abs(net)) < 0.008
    assert np.max(np.abs(net_angles)) < 0.003 < np.max(np.abs(raw_angles))


def test_the_line_with_the_galerkin_tension_stepped_at_the_rollers_differs_by_the_cabins_steps_and_the_normal():
    # The line's own string, stepped at the rollers (galerkin.horizontal_tension = "stepped"): the gap is the
    # cabins' steps and the multibody's forces along the normal. Measured: raw -0.30 .. +2.29 % (the normal's
    # magnitude, F sqrt(1 + t^2)), less the gap -0.49 .. +0.17 %; beam angles raw 0.20 %, less it 0.20 %
    raw, net, raw_angles, net_angles = _differences("line")
    assert np.max(np.abs(raw)) > 0.02
    assert np.max(np.abs(net)) < 0.006
    assert np.max(np.abs(net_angles)) < 0.003 and np.max(np.abs(raw_angles)) < 0.003


@pytest.mark.parametrize(("name", "bound"), [("battery8-hold-down", 0.0015), ("towers2", 0.0015)])
def test_hold_down_and_two_towers_agree_less_the_gap(name, bound):
    # measured: battery8-hold-down 0.12 % (raw 0.14-0.19 %: the hold-down rollers push down, the gap's sign
    # follows); towers2 0.02-0.13 % (raw the same: its rollers kink the rope little)
    _, net, _, net_angles = _differences(name)
    assert np.max(np.abs(net)) < bound
    assert np.max(np.abs(net_angles)) < 0.003


def test_no_towers_no_gap():
    assert metrics.static_model_gap(load_scenario("bare-string")) is None


def test_the_checks_compare_the_second_model_less_the_gap():
    a = synthetic.static(1.0, model="galerkin")
    b = synthetic.static(1.0, forces=tuple(f + 100.0 for f in a.sheave_forces), model="mbs")
    b = dataclasses.replace(b, rocker_angle=b.rocker_angle + 3e-5)
    gap = metrics.StaticGap(np.full(len(a.sheave_forces), 100.0), np.array([3e-5]), "less the test's gap")
    plain = {c.name: c for c in metrics.static_checks("static", "x", a, b, with_rocker=True)}
    assert not plain["sheave 1 force, x"].passed and not plain["rocker angle, x"].passed
    less = {c.name: c for c in metrics.static_checks("static", "x", a, b, with_rocker=True, gap=gap)}
    assert less["sheave 1 force, x"].difference == pytest.approx(0.0, abs=1e-12)
    assert less["rocker angle, x"].difference == pytest.approx(0.0, abs=1e-12)
    assert "less the test's gap" in less["sheave 1 force, x"].how
