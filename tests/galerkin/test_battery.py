"""The roller battery in the Galerkin model: the exact string with every beam in moment balance,
and the one-level battery is the rocker."""

import dataclasses

import numpy as np
import pytest
from battery_cases import POSITIONS, battery, exact_battery, one_level

from galerkin import static, supports
from galerkin.integrators import INTEGRATORS
from galerkin.model import simulate, solve_static
from galerkin.system import build
from ropeway_spec.errors import ScenarioError
from ropeway_spec.results import output_times
from ropeway_spec.scenario import load_scenario

#: EI = 0 and the residual flexibility: the string's statics up to the self-weight's series tail.
EXACT = ["rope.bending_stiffness=0", "galerkin.modes=64"]


@pytest.mark.parametrize("push", ["normal", "vertical"])
@pytest.mark.parametrize("rollers", [4, 8])
@pytest.mark.parametrize("position", POSITIONS)
def test_battery_statics_against_the_exact_string_polygon(rollers, position, push):
    # Measured (64 modes, EI = 0): angles within 4e-5 of the largest beam angle, roller forces within
    # 5e-7 of each roller's own; the tops within 1e-6 m. Tolerances 10x. The exact string takes the
    # rope's push on the beams as galerkin.roller_push says (battery4 sets "normal").
    s = battery(rollers, position, [*EXACT, f"galerkin.roller_push={push}"])
    angles, forces, tops = exact_battery(s)
    st = solve_static(s)
    assert st.sheave_forces.shape == (rollers,) and st.beam_angles.shape == (rollers - 1,)
    scale = np.abs(angles).max()
    assert scale > 2e-3  # the beams turn by mrad
    np.testing.assert_allclose(st.beam_angles, angles, atol=4e-4 * scale, rtol=0)
    np.testing.assert_allclose(st.sheave_forces, forces, rtol=5e-6)
    np.testing.assert_allclose(st.sheave_points, tops, atol=1e-5)
    assert st.rocker_angle == st.beam_angles[0] and st.solver["static_residual"] < 1e-9


REFERENCE = ["galerkin.modes=32", "simulation.duration=0.6", "cabin.position=45", "support.pivot_damping=500"]


def test_one_level_battery_is_the_rocker():
    # The one-level battery is the rocker's Tower: the same numbers, bit for bit, on the default modal solver.
    rocker = load_scenario("reference", REFERENCE + ["galerkin.kernel=numpy"])
    one = one_level(rocker)
    a, b = simulate(rocker), simulate(one)
    assert a.static.rocker_angle == b.static.rocker_angle and list(b.static.beam_angles) == [b.static.rocker_angle]
    np.testing.assert_array_equal(a.static.sheave_forces, b.static.sheave_forces)
    for name in ("rocker_angle", "sheave_forces", "cabin_y", "rope_w_at_cabin", "probe_w"):
        np.testing.assert_allclose(
            getattr(b, name), getattr(a, name), rtol=0, atol=1e-12 * np.abs(getattr(a, name)).max()
        )
    assert b.beam_angles.shape == (len(b.t), 1) and "rocker_angle" in b.columns(with_rocker=True)


@pytest.mark.parametrize("push", ["vertical", "normal"])
def test_the_general_battery_equations_at_one_level_are_the_rocker_s(push):
    # The tree's kinematics and Lagrange equations (galerkin.battery) with one beam against the rocker's
    # own (galerkin.supports), both on LSODA (rtol 1e-6): static to 1e-15 rad, the run to 1e-6 of the peak
    # angle (measured 2e-7: the two right-hand sides differ by rounding, LSODA's error control does the rest),
    # with the rope's push vertical or normal to the rope (G_y - t G_x against the levers -(x - x_p) - (y - y_p) t).
    rocker = load_scenario("reference", REFERENCE + ["galerkin.solver=LSODA", f"galerkin.roller_push={push}"])
    plain = build(rocker)
    tree = dataclasses.replace(plain, towers=supports.combine((supports.battery_tower(one_level(rocker)),)))
    t = output_times(rocker)
    runs = []
    for system in (plain, tree):
        state = static.solve(system)
        y0 = np.concatenate([state.T, state.z, np.zeros(system.n + system.nz)])
        runs.append((state, INTEGRATORS["LSODA"](system, y0, t, rocker.galerkin, None)[0]))
    (sa, ya), (sb, yb) = runs
    assert abs(sa.z[0] - sb.z[0]) < 1e-15 and np.allclose(sa.forces, sb.forces, rtol=1e-12)
    n = plain.n
    peak = np.abs(ya[:, n]).max()
    assert np.abs(ya[:, n] - yb[:, n]).max() < 1e-6 * peak
    assert np.abs(ya[:, :n] - yb[:, :n]).max() < 1e-6 * np.abs(ya[:, :n]).max()


def test_the_normal_push_turns_the_battery_beams():
    # On battery4 with the cabin on the battery the push's horizontal part (F tan t at the rollers' 0.45-0.75 m
    # above their pivots) moves the roller forces by 0.36 % of their own and the beam angles by 0.93 % of the
    # largest (measured): far more than the 5e-6 and 4e-4 the statics test holds each push to, so it tests it.
    normal, vertical = (
        solve_static(battery(4, 54.0, [*EXACT, f"galerkin.roller_push={push}"])) for push in ("normal", "vertical")
    )
    scale = np.abs(vertical.beam_angles).max()
    assert np.abs(normal.beam_angles - vertical.beam_angles).max() > 5e-3 * scale
    assert np.max(np.abs(normal.sheave_forces / vertical.sheave_forces - 1)) > 2e-3


def test_the_modal_integrator_refuses_the_normal_push():
    with pytest.raises(ScenarioError, match="galerkin.roller_push: the modal integrator") as info:
        simulate(load_scenario("reference", ["galerkin.roller_push=normal", "simulation.duration=0.01"]))
    assert "\n" not in str(info.value)


def test_the_modal_integrator_refuses_a_battery_of_two_levels():
    with pytest.raises(ScenarioError, match="galerkin.solver: the modal integrator") as info:
        overrides = ["galerkin.solver=modal", "galerkin.roller_push=vertical", "simulation.duration=0.01"]
        simulate(load_scenario("battery4", overrides))
    assert "\n" not in str(info.value)


def test_battery_run_keeps_every_beam_and_roller():
    s = load_scenario("battery4", ["galerkin.modes=16", "simulation.duration=0.2", "cabin.position=48"])
    r = simulate(s)
    assert r.sheave_forces.shape == (len(r.t), 4) and r.beam_angles.shape == (len(r.t), 3)
    np.testing.assert_allclose(r.beam_angles[0], r.static.beam_angles, atol=1e-9)
    np.testing.assert_allclose(r.sheave_forces[0], r.static.sheave_forces, rtol=1e-6)
    columns = r.columns(with_rocker=True)
    assert "rocker_angle" not in columns and [f"beam{j}_angle" in columns for j in (1, 2, 3)] == [True] * 3
