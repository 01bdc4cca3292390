"""The multibody model on an inclined chord (rope.right_height) against the exact string about the chord.

The ANCF rope is geometrically exact: its frictionless sheaves and the
carriage's sliding joint push along the rope's normal, whose horizontal part
F (h/L) steps the horizontal tension at each point force, and its weight per
horizontal metre follows the local slope, mu g sqrt(1 + w'^2), not the chord's.
On a level span both are second order in the slopes; on an inclined chord
they are first order in h/L times F/S or the slope about the chord (README,
"Inclined spans"), which the tolerances below state beside the known
discretisation error.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mbs_ropeway import signals
from mbs_ropeway.model import simulate, solve_static
from mbs_ropeway.static import equilibrate
from mbs_ropeway.system import build
from ropeway_spec.errors import SolverError
from ropeway_spec.scenario import load_scenario
from ropeway_xcheck.cli import main
from validation import exact

L, S, MU, G = 100.0, 196200.0, 6.4, 9.81
H = 10.0
"""Right anchor height of the self-weight cases, m (chord slope 0.1)."""

#: The reference scenario's static result before rope.right_height existed (float.hex), taken
#: from the code of the commit before it: w every 50th grid point, sheave forces, rocker angle.
REFERENCE_BEFORE = {
    "w": [
        "0x0.0p+0",
        "0x1.34c0ffe5587b7p-6",
        "0x1.764c18e3f40acp-5",
        "0x1.49e1a39f417b9p-4",
        "0x1.f9631d68f74e1p-4",
        "0x1.64d54b9a08e19p-3",
        "0x1.dd5c19f15bbabp-3",
        "0x1.332306f51144fp-2",
        "0x1.7fc99f3955005p-2",
        "0x1.d4a1e29bf0549p-2",
        "0x1.18cadc106d370p-1",
        "0x1.157b4921631eep-1",
        "0x1.16228b5e5f426p-1",
        "0x1.cdefddbeaf0b5p-2",
        "0x1.73921a7227d5cp-2",
        "0x1.2165ca3aa13acp-2",
        "0x1.aed5beab71428p-3",
        "0x1.2b429ac07bf5ep-3",
        "0x1.70242558c2f83p-4",
        "0x1.55104c95f0b81p-5",
        "0x1.6c4970012eb6fp-10",
    ],
    "forces": ["0x1.028bbc3f0f8f2p+12", "0x1.02738c041f7d2p+12"],
    "angle": "-0x1.0e19b8240537cp-11",
}


def test_level_span_gives_the_reference_statics_bit_for_bit():
    # right_height = 0 (the default, or set) leaves every number of the reference statics as it was,
    # on the earlier mesh (mbs.material_mesh = false; the default mesh moves the hinges by about 1 cm)
    # with the hinges left where it puts them (mbs.settle_hinges = false).
    earlier = ["mbs.material_mesh=false", "mbs.settle_hinges=false"]
    for overrides in (earlier, ["rope.right_height=0.0", *earlier]):
        st = solve_static(load_scenario("reference", overrides))
        assert [float(v).hex() for v in st.w[::50]] == REFERENCE_BEFORE["w"]
        assert [float(v).hex() for v in st.sheave_forces] == REFERENCE_BEFORE["forces"]
        assert float(st.rocker_angle).hex() == REFERENCE_BEFORE["angle"]


def _self_weight(anchor: str):
    sc = load_scenario("bare-string", ["cabin.load=none", f"rope.right_height={H}", f"rope.right_anchor={anchor}"])
    st = solve_static(sc)
    ref = exact.inclined_self_weight(st.x, L, H, S, MU, G)
    sag = MU * G * math.hypot(1.0, H / L) * L**2 / (8 * S)
    return st, ref, sag


def test_self_weight_with_fixed_anchors_is_the_parabola_about_the_chord():
    # 0.40 m of sag below a chord rising 10 m. The weight per horizontal metre of the exact
    # rope follows its slope (0.1 +- 4 f / L): +-0.16 % along the span, antisymmetric; with the
    # level span's order-w'^2 terms that is 2.1e-4 of the sag (measured; level: 2.3e-5).
    # Allowed: 5e-4 of the sag.
    st, ref, sag = _self_weight("fixed")
    assert st.w[0] == pytest.approx(0.0, abs=1e-12) and st.w[-1] == pytest.approx(H, abs=1e-12)
    assert np.max(np.abs(st.w - ref)) < 5e-4 * sag
    assert st.max_sag == pytest.approx(sag, rel=5e-4)
    left, right = st.extra["horizontal_tension_left_N"], st.extra["horizontal_tension_right_N"]
    assert left == pytest.approx(S, rel=2e-5) and right == pytest.approx(S, rel=2e-5)


def test_self_weight_with_a_counterweight_moves_by_the_end_shift_along_the_chord():
    # The counterweight end slides horizontally at the height h; the rope's length over the
    # chord (8 f^2 / (3 L) = 4.3 mm) pulls it in by that, so the heights near it move by
    # (h / L) times the shift (0.43 mm): measured 1.2e-3 of the sag in all. Allowed: that
    # shift term plus 3e-4 of the sag (the fixed-anchor case's allowance without its margin).
    st, ref, sag = _self_weight("counterweight")
    shift = st.extra["right_end_shift_m"]
    assert -5e-3 < shift < -4e-3
    assert np.max(np.abs(st.w - ref)) < (H / L) * abs(shift) + 3e-4 * sag
    assert st.extra["horizontal_tension_right_N"] == S


def test_point_load_between_fixed_sheaves_on_an_inclined_chord():
    # Level 1 on a chord rising 5 m (slope 0.05), the sheave tops on the chord, the cabin's
    # weight at 25 m. Measured against the string polygon about the chord: sheave forces
    # 0.11 % and 0.09 % off, w 0.23 % of its largest deflection from the chord (level span:
    # 0.023 %, 0.016 % and 0.18 %; at slope 0.1: 0.32 %, 0.23 % and 0.70 %, growing with h/L).
    # Allowed: 0.3 % in the forces and 0.5 % in w.
    h = 5.0
    sc = load_scenario("level1", [f"rope.right_height={h}", f"support.sheave_top=[{0.5 * h}, {0.6 * h}]"])
    st = solve_static(sc)
    springs = [(50.0, 0.5 * h, 1e6), (60.0, 0.6 * h, 1e6)]
    w_ref, f_ref = exact.inclined_string_static(st.x, L, h, S, MU, G, springs, [(25.0, 400 * G)])
    peak = np.max(np.abs(w_ref - h * st.x / L))
    assert np.max(np.abs(st.w - w_ref)) < 5e-3 * peak
    assert np.allclose(st.sheave_forces, f_ref, rtol=3e-3)
    assert np.allclose(st.sheave_points, [[50.0, 0.5 * h], [60.0, 0.6 * h]], atol=1e-12)


def test_a_standing_cabin_stays_at_the_inclined_static_equilibrium():
    # The reference rocker with its pivot on a chord rising 5 m, the cabin standing at 30 m:
    # 50 steps from the static state change nothing beyond the Newton tolerance, and the
    # outputs are absolute heights (the rope under the cabin near the chord's 1.5 m).
    overrides = ["rope.right_height=5.0", "support.pivot=[55.0, 2.75]", "cabin.speed=0", "cabin.position=30"]
    run = simulate(load_scenario("reference", [*overrides, "simulation.duration=0.05"]))
    st = run.static
    assert 0.8 * 0.05 < st.rocker_angle < 1.2 * 0.05
    assert np.max(np.abs(run.sheave_forces - st.sheave_forces)) < 1e-3 * st.sheave_forces.max()
    assert np.max(np.abs(run.probe_w - np.interp(run.probe_x, st.x, st.w))) < 1e-5
    assert run.rope_w_at_cabin[0] == pytest.approx(np.interp(30.0, st.x, st.w), abs=1e-5)
    assert 1.0 < run.rope_w_at_cabin[0] < 1.5


def test_a_moving_cabin_starts_at_rest_relative_to_the_chord():
    # The oscillator cabin starts travelling up the chord with the rope under it (dy/dt = v h/L,
    # as the Galerkin model's cabin at rest about the chord): its spring force stays near m g
    # (measured 3.0 % off in the first 0.1 s, level span 3.1 %; a cabin started at rest in y
    # would hit the spring at v h/L = 1 m/s, about five times m g).
    overrides = ["rope.right_height=5.0", "support.pivot=[55.0, 2.75]", "cabin.position=10"]
    run = simulate(load_scenario("reference", [*overrides, "simulation.duration=0.1"]))
    weight = 400 * G
    assert np.max(np.abs(run.cabin_force - weight)) < 0.1 * weight
    hanging = run.cabin_y - run.rope_w_at_cabin  # -m g / k at rest on the spring
    assert np.max(np.abs(hanging + weight / 1e6)) < 1e-3


@pytest.mark.parametrize(
    "args, words",
    [
        (["bare-string", "--set", "rope.right_height=inf"], "rope.right_height: must be finite"),
        (["reference", "--set", "rope.right_height=10"], "support.pivot"),
    ],
)
def test_bad_input_exits_2_with_one_line_naming_the_key(tmp_path, capfd, args, words):
    # The second: the pivot left at y = 0 under a chord 5.5 m up there (the rope passes clear
    # above the sheaves, the rocker finds no equilibrium).
    out = tmp_path / "out"
    assert main(["mbs", *args, "--static", "--no-figures", "--out", str(out)]) == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]
    assert not out.exists()


#: A long inclined rope with a cabin in the first 40 % of its element: 220 m rising 30 m, 440 elements (0.5 m),
#: a 400 kg force cabin at 125.1 m.
STEEP = ["rope.span=220.0", "rope.right_height=30.0", "mbs.elements=440", "cabin.load=force", "cabin.position=125.1"]


def test_a_cabin_on_a_long_inclined_line_rests_on_the_exact_string():
    # On the earlier mesh (chord x) the rope's material slides along the chord while it takes its sag, the
    # sliding joint's material under the cabin with it, and Exudyn's static solve finds no equilibrium (the
    # slow test below; measured the same on 440 m rising 30 m at 880 elements); the material mesh starts the
    # rope where its material rests. Against the string polygon about the chord: w within 1.5 % of the
    # largest deflection from the chord (the first-order h/L terms of the module docstring; measured 0.57 %).
    st = solve_static(load_scenario("bare-string", STEEP))
    w_ref, _ = exact.inclined_string_static(st.x, 220.0, 30.0, S, MU, G, [], [(125.1, 400 * G)])
    peak = np.max(np.abs(w_ref - 30.0 * st.x / 220.0))
    assert np.max(np.abs(st.w - w_ref)) < 1.5e-2 * peak


@pytest.mark.slow
def test_the_earlier_mesh_finds_no_equilibrium_there():
    # The same rope and cabin on the chord-x mesh: Exudyn's static solve fails (7 s of Newton retries).
    with pytest.raises(SolverError):
        solve_static(load_scenario("bare-string", [*STEEP, "mbs.material_mesh=false"]))


def test_the_hinge_nodes_rest_on_their_sheaves():
    # One fixed sheave 0.3 m up at 50 m under the bare rope: the hinge node of the material mesh rests on
    # the contact point within 0.1 mm (measured 6 um); on the earlier mesh the counterweight pulls it
    # 1.4 mm beside it, on a 440 m line decimetres.
    offsets = {}
    for mesh in ("true", "false"):
        sc = load_scenario(
            "bare-string",
            [
                "cabin.load=none",
                "support.type=fixed",
                "support.sheave_x=[50.0]",
                "support.sheave_top=[0.3]",
                f"mbs.material_mesh={mesh}",
            ],
        )
        system = build(sc)
        equilibrate(system)
        hinge = int(np.argmin(np.abs(system.rope.x_ref - 50.0)))
        offsets[mesh] = abs(float(signals.element_ends(system)[0][hinge, 0]) - 50.0)
    assert offsets["true"] < 1e-4 < 1e-3 < offsets["false"]
