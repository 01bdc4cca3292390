"""Several towers on one rope in the multibody model: the exact string polygon with every beam in moment
balance, and towers that are one tower split in two give that tower's numbers."""

import numpy as np
import pytest
from towers_cases import POSITIONS, fixed_and_rocker, two_batteries

from mbs_ropeway.model import simulate, solve_static
from ropeway_spec.scenario import from_dict, load_scenario
from validation.metrics import exact_towers


@pytest.mark.parametrize("case", [fixed_and_rocker, two_batteries])
@pytest.mark.parametrize("position", POSITIONS)
def test_towers_statics_against_the_exact_string_polygon(case, position):
    # Measured (towers2's 400 elements, circle contact, EI = 100 N m^2, the material mesh, against the exact
    # string with the rope's push normal to it, as towers2's galerkin.roller_push): sheave forces within 0.37 %
    # of each sheave's own, beam angles within 0.37 % of the largest, contact points within 0.16 mm (the
    # vertical push: 1.3 %, 0.80 %, 0.29 mm). Tolerances as the battery's: 1.2 %, 1.5 %, 1 mm.
    s = case(position)
    angles, forces, points = exact_towers(s)
    st = solve_static(s)
    assert st.sheave_forces.shape == (s.sheave_count,) and st.beam_angles.shape == (s.beam_count,)
    scale = np.abs(angles).max()
    np.testing.assert_allclose(st.beam_angles, angles, atol=0.015 * scale, rtol=0)
    np.testing.assert_allclose(st.sheave_forces, forces, rtol=0.012)
    np.testing.assert_allclose(st.sheave_points, points, atol=1e-3)
    assert st.rocker_angle == st.beam_angles[0]
    joints = sorted(k for k in st.extra if k.endswith("_joint_force_y_N"))
    assert joints == [f"tower{i + 1}_joint_force_y_N" for i, t in enumerate(s.towers) if t.type != "fixed"]


def test_one_fixed_tower_split_in_two_gives_the_same_numbers():
    # The same sheaves, contacts and hinges built tower by tower, in the same order: equal to rounding
    # (measured equal); tolerance 1e-9 of the forces.
    one = load_scenario("level2", ["cabin.position=30"])
    data = one.to_dict()
    sup = data["support"]
    data["support"] = [
        sup | {"sheave_x": sup["sheave_x"][:1], "sheave_top": sup["sheave_top"][:1]},
        sup | {"sheave_x": sup["sheave_x"][1:], "sheave_top": sup["sheave_top"][1:]},
    ]
    a, b = solve_static(one), solve_static(from_dict(data, source="split"))
    np.testing.assert_allclose(b.sheave_forces, a.sheave_forces, rtol=1e-9)
    np.testing.assert_allclose(b.w, a.w, rtol=0, atol=1e-9)


def test_a_run_over_two_towers_keeps_every_roller_and_beam():
    r = simulate(two_batteries(48.0, ["simulation.duration=0.05"]))
    assert r.sheave_forces.shape == (len(r.t), 8) and r.beam_angles.shape == (len(r.t), 6)
    np.testing.assert_allclose(r.beam_angles[0], r.static.beam_angles, atol=1e-6)
    np.testing.assert_allclose(r.sheave_forces[0], r.static.sheave_forces, rtol=0.02)
    columns = r.columns(with_rocker=True)
    assert "rocker_angle" not in columns and [c for c in columns if c.startswith("beam")] == [
        f"beam{j}_angle" for j in range(1, 7)
    ]
