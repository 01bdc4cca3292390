"""The Galerkin model on an inclined chord (rope.right_height) against the exact string about the chord."""

import math

import numpy as np
import pytest

from galerkin.model import simulate, solve_static
from ropeway_spec.scenario import load_scenario
from ropeway_xcheck.cli import main
from validation import exact

L, S, MU, G = 100.0, 196200.0, 6.4, 9.81
H = 10.0
"""Right anchor height of the cases, m (chord slope 0.1)."""
FACTOR = math.hypot(1.0, H / L)
"""Rope length per horizontal metre along the chord: the weight per horizontal metre is mu g FACTOR."""

#: The reference scenario's static result before rope.right_height existed (float.hex), taken
#: from the code of the commit before it: w every 50th grid point, sheave forces, rocker angle.
REFERENCE_BEFORE = {
    "w": [
        "0x0.0p+0",
        "0x1.34b5c1b91a08cp-6",
        "0x1.763d1333f96a0p-5",
        "0x1.49d4d85839a80p-4",
        "0x1.f94fe01eefb98p-4",
        "0x1.64c7af197e4c5p-3",
        "0x1.dd49ae69defc8p-3",
        "0x1.3316fe5835722p-2",
        "0x1.7fba481316143p-2",
        "0x1.d48ea8e7199a0p-2",
        "0x1.18c8627ec0f61p-1",
        "0x1.1577e0d1c6fa9p-1",
        "0x1.162003c80d504p-1",
        "0x1.cdee8ae6f5803p-2",
        "0x1.7393ae5fbc73cp-2",
        "0x1.216a0008867dcp-2",
        "0x1.aee2c2312c2dcp-3",
        "0x1.2b53a91a8a3e1p-3",
        "0x1.704dc2d8ac385p-4",
        "0x1.557289aecc352p-5",
        "0x1.7b979c12264a4p-10",
    ],
    "forces": ["0x1.0275cbdc75ec0p+12", "0x1.026d49571835cp+12"],
    "angle": "-0x1.0ad141b3ee011p-11",
}


def self_weight_bound(modes: int) -> float:
    """The truncated self-weight series' bound mu g FACTOR L^2 / (pi^3 S N^2), m (tests/galerkin/test_static.py)."""
    return MU * G * FACTOR * L**2 / (math.pi**3 * S * modes**2)


def test_level_span_gives_the_reference_statics_as_before():
    # right_height = 0 (the default, or set) leaves every number of the reference statics as it was: bit for
    # bit when the inclined spans landed; since then the mode shapes at many points come from a rotation
    # recurrence (the compiled step's speed-up), which moves them by rounding only (measured: w by 7e-16 of
    # its peak, the forces and the angle not at all)
    def close(values, pinned):
        return np.allclose(np.array(values), [float.fromhex(v) for v in pinned], rtol=1e-12, atol=0.0)

    for overrides in ([], ["rope.right_height=0.0"]):
        st = solve_static(load_scenario("reference", overrides))
        assert close(st.w[::50], REFERENCE_BEFORE["w"])
        assert close(st.sheave_forces, REFERENCE_BEFORE["forces"])
        assert close([st.rocker_angle], [REFERENCE_BEFORE["angle"]])
    level = solve_static(load_scenario("reference", ["rope.right_height=0.0"]))
    assert np.array_equal(level.w, solve_static(load_scenario("reference")).w)  # one code path: identical


def test_self_weight_is_the_parabola_about_the_chord():
    # Bare string, EI = 0, 64 modes: w = h x / L + mu g FACTOR x (x - L) / (2 S), the absolute
    # height; within the self-weight series' tail (measured 1.93e-5 m against a bound of 2.5e-5 m).
    modes = 64
    sc = load_scenario(
        "bare-string",
        ["cabin.load=none", "rope.bending_stiffness=0", f"galerkin.modes={modes}", f"rope.right_height={H}"],
    )
    st = solve_static(sc)
    ref = exact.inclined_self_weight(st.x, L, H, S, MU, G)
    assert st.w[0] == 0.0 and st.w[-1] == pytest.approx(H, abs=1e-12)
    assert np.max(np.abs(st.w - ref)) < self_weight_bound(modes)
    assert st.max_sag == pytest.approx(MU * G * FACTOR * L**2 / (8 * S), abs=self_weight_bound(modes))


def inclined_level1(h: float, extra: tuple[str, ...] = ()) -> list[str]:
    """Level 1 on a chord rising h: the sheave tops on the chord (as on the level seed), EI = 0, 64 modes."""
    tops = f"[{0.5 * h}, {0.6 * h}]"
    return [
        f"rope.right_height={h}",
        f"support.sheave_top={tops}",
        "rope.bending_stiffness=0",
        "galerkin.modes=64",
        *extra,
    ]


def test_point_load_between_fixed_sheaves_on_an_inclined_chord():
    # The string polygon about the chord: cabin weight at 25 m, two sheaves on penalty springs
    # whose tops lie on the chord. With the residual flexibility only the self-weight's tail is
    # left (measured: w 1.9e-5 m, forces 3.5e-6 of the larger).
    st = solve_static(load_scenario("level1", inclined_level1(H)))
    springs = [(50.0, 0.5 * H, 1e6), (60.0, 0.6 * H, 1e6)]
    w_ref, f_ref = exact.inclined_string_static(st.x, L, H, S, MU, G, springs, [(25.0, 400 * G)])
    bound = self_weight_bound(64)
    assert np.max(np.abs(st.w - w_ref)) < bound
    assert np.max(np.abs(st.sheave_forces - f_ref)) < 2.4e4 * bound + 1e-6 * f_ref.max()
    assert np.array_equal(st.sheave_points, np.array([[50.0, 0.5 * H], [60.0, 0.6 * H]]))


def inclined_reference(h: float = 5.0) -> list[str]:
    """The reference rocker with its pivot on the chord rising h (slope 0.05 at the default)."""
    return [f"rope.right_height={h}", f"support.pivot=[55.0, {0.55 * h}]"]


def test_rocker_on_an_inclined_chord_balances_on_the_exact_string():
    # The rocker follows the chord (about atan(h/L) = 0.05 rad): at its angle the exact string
    # resting on its sheave points (springs of the contact stiffness) carries the model's forces,
    # and the pivot moment of those forces and the rocker's weight vanishes.
    sc = load_scenario("reference", [*inclined_reference(), "rope.bending_stiffness=0", "galerkin.modes=64"])
    st = solve_static(sc)
    assert 0.8 * 0.05 < st.rocker_angle < 1.2 * 0.05
    springs = [(x, y, 1e6) for x, y in st.sheave_points]
    _, f_ref = exact.inclined_string_static(st.sheave_points[:, 0], L, 5.0, S, MU, G, springs)
    assert np.max(np.abs(st.sheave_forces - f_ref)) < 2.4e4 * self_weight_bound(64) + 1e-6 * f_ref.max()
    s = sc.support
    total = s.body_mass + 2 * s.sheave_mass
    moment = exact.rocker_moment(st.sheave_forces, st.sheave_points, s.pivot, st.rocker_angle, s.axle_height, total, G)
    assert abs(moment) < 1e-9 * s.half_spacing * st.sheave_forces.sum()


@pytest.mark.parametrize("solver", ["modal", "Radau"])
def test_a_standing_cabin_stays_at_the_inclined_static_equilibrium(solver):
    # A cabin at rest on an inclined rope with a rocker: the run starts from the static state and
    # stays there (the chord enters the contacts' heights and the rocker's rope slope alike in the
    # static solve, the right-hand side and the modal integrator).
    overrides = [*inclined_reference(), "cabin.speed=0", "cabin.position=30", "galerkin.modes=32"]
    sc = load_scenario("reference", [*overrides, f"galerkin.solver={solver}", "simulation.duration=0.2"])
    run = simulate(sc)
    st = run.static
    assert np.max(np.abs(run.sheave_forces - st.sheave_forces)) < 1e-6 * st.sheave_forces.max()
    assert np.max(np.abs(run.rocker_angle - st.rocker_angle)) < 1e-9
    assert np.max(np.abs(run.probe_w - np.interp(run.probe_x, st.x, st.w))) < 1e-8
    assert run.rope_w_at_cabin[0] == pytest.approx(np.interp(30.0, st.x, st.w), abs=1e-9)


def test_modal_and_radau_agree_on_an_inclined_passage():
    # The cabin crossing the tilted rocker: the modal integrator (chord terms in the rocker's
    # penetration levels) against Radau on the right-hand side, within 0.5 % of the peaks.
    overrides = [*inclined_reference(), "cabin.position=35", "galerkin.modes=32", "simulation.duration=1.0"]
    runs = [simulate(load_scenario("reference", [*overrides, f"galerkin.solver={s}"])) for s in ("modal", "Radau")]
    a, b = runs
    scale = np.max(np.abs(b.sheave_forces))
    assert np.max(np.abs(a.sheave_forces - b.sheave_forces)) < 5e-3 * scale
    assert np.max(np.abs(a.rocker_angle - b.rocker_angle)) < 5e-3 * np.max(np.abs(b.rocker_angle))
    assert a.cabin_y[-1] == pytest.approx(b.cabin_y[-1], abs=1e-3)


@pytest.mark.parametrize(
    "argv, words",
    [
        (["bare-string", "--set", "rope.right_height=nan"], "rope.right_height: must be finite"),
        (["bare-string", "--set", "rope.right_height='high'"], "rope.right_height: expected a number"),
        (["bare-string", "--set", "rope.right_height=-150"], "rope.right_height: |-150.0| m is more than the span"),
        (["reference", "--set", f"rope.right_height={H}"], "support: the rope is off both rocker sheaves"),
    ],
)
def test_bad_input_exits_2_with_one_line_naming_the_key(tmp_path, capsys, argv, words):
    # The third: the pivot left at y = 0 under a chord 5.5 m up there, so the rope passes clear above it.
    out = tmp_path / "out"
    assert main(["galerkin", *argv, "--static", "--no-figures", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err
    assert "support.pivot" in err or "rope.right_height" in err
    assert not out.exists()
