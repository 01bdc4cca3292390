"""The multibody carriage (cabin.load = "carriage") against closed forms, the
cable-way model on a rigid rope, its own energy, and the command line."""

from __future__ import annotations

import csv
import math
import time

import exudyn as exu
import numpy as np
import pytest

from cableway import ode
from cableway.limit import cableway_of
from mbs_ropeway import carriage, integrators, shape, signals
from mbs_ropeway.dynamics import start_motion
from mbs_ropeway.model import simulate
from mbs_ropeway.static import equilibrate
from mbs_ropeway.system import build
from ropeway_spec.results import CARRIAGE_SIGNALS
from ropeway_spec.scenario import load_scenario
from ropeway_xcheck.cli import main

OVT = exu.OutputVariableType

#: A level rope that does not give: 1e10 N tension (the vehicle deflects it by
#: 0.2 um), 10 g/m, no tower. Exudyn's Newton tolerance is relative to the
#: start residual, which the tension makes huge: 1e-10 keeps the vehicle's
#: forces converged (at 1e-4 the swing gains 2.4x its amplitude in 1 s).
RIGID = [
    "rope.span=40",
    "rope.tension=1e10",
    "rope.mass_per_length=0.01",
    "rope.axial_stiffness=1e13",
    "rope.damping=0",
    "support.type=none",
    "mbs.elements=40",
    "mbs.newton_rtol=1e-10",
    "output.probes=[20.0]",
    "cabin.position=5",
]


def _crossings(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Times where y changes sign (linear interpolation), s."""
    i = np.flatnonzero(np.sign(y[:-1]) * np.sign(y[1:]) < 0)
    return t[i] + y[i] / (y[i] - y[i + 1]) * (t[i + 1] - t[i])


def test_free_swing_has_the_compound_pendulum_period():
    # Trolley held by a stiff towing spring (1e8 N/m) on the rigid rope, no
    # swing damper, 0.02 rad: T = 2 pi sqrt((I3 + m3 l^2) / (m3 g l)) = 3.172 s.
    # Amplitude correction (1 + beta^2 / 16) 2.5e-5, the spring's give 1e-5, the
    # integrator's phase error (omega h)^2 / 12 3e-7: 1e-4 holds them all.
    s = load_scenario(
        "carriage",
        [*RIGID, "cabin.speed=0", "cabin.swing_damping=0", "cabin.towing_stiffness=1e8", "simulation.duration=5"],
    )
    run = simulate(s, disturbance=carriage.Disturbance(swing=0.02))
    c = s.cabin
    exact = 2 * math.pi * math.sqrt((c.cabin_inertia + c.mass * c.hanger_length**2) / (c.mass * 9.81 * c.hanger_length))
    half = np.diff(_crossings(run.t, run.extra["cabin_swing_angle"]))
    print(f"half periods {half} s, period {2 * half.mean():.6f} s, exact {exact:.6f} s")
    assert len(half) >= 2
    assert 2 * half.mean() == pytest.approx(exact, rel=1e-4)


@pytest.mark.parametrize("wheelbase", [0.5, pytest.param(0.0, marks=pytest.mark.slow)])
def test_rigid_level_rope_is_the_cable_way_at_alpha_zero(wheelbase):
    # The carriage's masses, springs and dampers, drive at 3 m/s from t = 0
    # (w0 R = speed), 4 s: the trolley's travel, the bearing deflection, the
    # swing angle and the excursion agree with the cable-way equations of motion
    # (RK45, rtol 1e-10) within 0.5 % of each peak (measured: 0.04 % at most,
    # the bearing deflection; the rest is the 1 ms generalized-alpha step), for
    # the two-wheel trolley and the point trolley alike (a straight rope: no kink).
    s = load_scenario(
        "carriage",
        [
            *RIGID,
            "cabin.speed=3",
            "simulation.duration=4",
            "simulation.output_step=0.01",
            f"cabin.trolley_wheelbase={wheelbase}",
        ],
    )
    run = simulate(s)
    ref = ode.simulate(cableway_of(s))  # alpha 0: the level chord
    assert np.allclose(run.t, ref.t)
    pairs = {
        "travel": (run.cabin_x - run.cabin_x[0], ref.s - ref.s[0]),
        "cabin_bearing_deflection": (run.extra["cabin_bearing_deflection"], ref.u),
        "cabin_swing_angle": (run.extra["cabin_swing_angle"], np.radians(ref.beta_deg)),
        "cabin_excursion": (run.extra["cabin_excursion"], ref.excursion),
        "towing_force": (run.extra["towing_force"], -s.cabin.towing_stiffness * ref.excursion),
    }
    for name, (mbs, exact) in pairs.items():
        error = np.max(np.abs(mbs - exact)) / np.max(np.abs(exact))
        print(f"{name}: {error:.2e} of the peak {np.max(np.abs(exact)):.4g}")
        assert error < 5e-3, name


def test_at_rest_the_trolley_lies_along_its_wheels_chord_and_the_forces_balance():
    # Static on the carriage scenario (the rope rises to the tower at 35 m):
    # the trolley's axis is the chord between its wheels on the rope; along it
    # the towing spring holds the weight's share W sin(theta) (within 3 %: each
    # wheel sits on the kink its load makes, where the cubic element's slope and
    # so the wheel's normal force tilt by a few 1e-4 rad; measured 1.8 %); the
    # trolley's force on the rope is W less the towing force's vertical part
    # (exact: only gravity, the tow and the wheels act on the vehicle); the bearing
    # hangs (m2 + m3) g cos(theta) / cf out along the normal; the cabin plumb.
    s = load_scenario("carriage")
    system = build(s)
    equilibrate(system)
    items, mbs, c, g = system.carriage, system.mbs, s.cabin, s.simulation.gravity
    x, y, theta = items.references["trolley"] + mbs.GetNodeOutput(items.nodes["trolley"], OVT.Coordinates)
    half = 0.5 * s.cabin.trolley_wheelbase
    wheels = x + half * math.cos(theta) * np.array([-1.0, 1.0])
    w = shape.deflection(signals.element_ends(system), system.rope.lengths, system.rope.x_ref, wheels)
    assert w[1] - w[0] == pytest.approx(2 * half * math.sin(theta), rel=1e-6)
    weight = (c.trolley_mass + c.bearing_mass + c.mass) * g
    force = carriage.static_state(mbs, items)[1]
    towing = c.towing_stiffness * (c.position - x)
    print(f"theta {theta:.5f} rad, towing {towing:.3f} N, rope force {-force:.3f} N")
    assert towing == pytest.approx(weight * math.sin(theta), rel=3e-2)
    assert signals.STATIC_SIGN * force == pytest.approx(weight - towing * math.sin(theta), rel=1e-9)
    bearing = items.references["bearing"][:2] + mbs.GetNodeOutput(items.nodes["bearing"], OVT.Coordinates)[:2]
    u = float((bearing - [x, y]) @ carriage.normal(theta)) - c.bearing_offset
    assert u == pytest.approx((c.bearing_mass + c.mass) * g * math.cos(theta) / c.bearing_stiffness, rel=1e-6)
    assert abs(mbs.GetNodeOutput(items.nodes["cabin"], OVT.Coordinates)[2]) < 1e-9


def _rope_energy(system) -> float:
    """Rope energy now, J: Exudyn's kinetic and strain energy per element, the
    self-weight (the consistent load: integral of mu g y over the reference
    length of the cubic elements) and the counterweight's -S x_right."""
    mbs, items, sc = system.mbs, system.rope, system.scenario
    total = 0.0
    for element in items.elements:
        for what in (exu.OutputVariableType.KineticEnergy, exu.OutputVariableType.PotentialEnergy):
            total += float(mbs.GetObjectOutputBody(element, what, localPosition=[0.0, 0.0, 0.0]))
    first, second = signals.element_ends(system)
    ell = items.lengths
    height = 0.5 * ell * (first[:, 1] + second[:, 1]) + ell**2 / 12 * (first[:, 3] - second[:, 3])
    total += sc.rope.mass_per_length * sc.simulation.gravity * float(np.sum(height))
    if sc.rope.right_anchor == "counterweight":
        total -= sc.rope.tension * float(mbs.GetNodeOutput(items.nodes[-1], exu.OutputVariableType.Coordinates)[0])
    return total


def _tilt_power(system) -> float:
    """Power of the towing force's tilt share (carriage.tilt_share) on the trolley now, W."""
    mbs, items, cabin = system.mbs, system.carriage, system.scenario.cabin
    q = items.references["trolley"] + mbs.GetNodeOutput(items.nodes["trolley"], OVT.Coordinates)
    x_drive = items.references["drive"][0] + mbs.GetNodeOutput(items.nodes["drive"], OVT.Coordinates)[0]
    share = carriage.tilt_share(cabin.towing_stiffness * (x_drive - q[0]), q[2])
    return float(np.dot(share[:2], mbs.GetNodeOutput(items.nodes["trolley"], OVT.Coordinates_t)[:2]))


def _energy_drift(step: float) -> tuple[float, float, float]:
    """Energy in motion (J) and the largest drift of the total energy without
    and with the tilt share's work, as fractions of it, over 2 s at ``step``:
    the reference rope without tower (50 elements) carrying the vehicle at
    35 m, drive at rest, every damper off, no numerical damping (spectral
    radius 1), the cabin swung by 0.2 rad and the bearing out by 2 cm (133 J
    in motion, up to 120 J of it passing into the rope and back)."""
    overrides = [
        "support.type=none",
        "mbs.elements=50",
        "rope.damping=0",
        "cabin.speed=0",
        "cabin.bearing_damping=0",
        "cabin.swing_damping=0",
        "mbs.spectral_radius=1",
        "mbs.newton_rtol=1e-10",
        f"mbs.step={step}",
    ]
    s = load_scenario("carriage", overrides)
    system = build(s)
    equilibrate(system)
    rest = _rope_energy(system) + carriage.energy(s, system.carriage, system.mbs)
    start_motion(system, carriage.Disturbance(swing=0.2, bearing=0.02))
    energy, power = [], []

    def record(t):  # before each step: the state at its start
        energy.append(_rope_energy(system) + carriage.energy(s, system.carriage, system.mbs))
        power.append(_tilt_power(system))

    ss = integrators.dynamic_settings(s.mbs, 0.0, 2.0, write_period=0.01)
    integrators.solve_dynamic(system.mbs, ss, s.mbs.integrator, progress=record)
    e, p = np.array(energy), np.array(power)
    work = np.concatenate([[0.0], np.cumsum(0.5 * step * (p[1:] + p[:-1]))])
    moving = e[0] - rest
    return moving, float(np.max(np.abs(e - e[0]))) / moving, float(np.max(np.abs(e - work - e[0]))) / moving


def test_energy_of_rope_and_vehicle_is_held_without_dampers():
    # The case of _energy_drift. The total less the work of the towing force's tilt share
    # (which keeps the tangent's direction and so is no potential force)
    # stays within 1e-4 of the energy in motion (measured 4.4e-5 at 1 ms); the
    # tilt share's own work is 1.5e-3 of it.
    moving, raw, held = _energy_drift(1e-3)
    print(f"h = 1 ms: {moving:.2f} J in motion, drift {raw:.2e} of it, {held:.2e} with the tilt share's work")
    assert held < 1e-4
    assert raw < 5e-3


@pytest.mark.slow
def test_energy_drift_shrinks_with_the_step():
    # The case of _energy_drift at 2 ms and 1 ms: the drift (with the tilt share's work)
    # halves with the step (measured 9.1e-5, 4.4e-5: first order).
    coarse, fine = _energy_drift(2e-3)[2], _energy_drift(1e-3)[2]
    print(f"drift {coarse:.2e} at 2 ms, {fine:.2e} at 1 ms")
    assert fine < 0.6 * coarse


@pytest.fixture(scope="module")
def carriage_run(tmp_path_factory):
    """``ropeway mbs carriage`` once, end to end (8 s, 200 elements)."""
    out = tmp_path_factory.mktemp("carriage") / "out"
    start = time.perf_counter()
    code = main(["mbs", "carriage", "--no-figures", "--out", str(out)])
    print(f"ropeway mbs carriage: {time.perf_counter() - start:.1f} s wall")
    return code, out


@pytest.mark.slow
def test_cli_writes_the_carriage_signals(carriage_run):
    code, out = carriage_run
    assert code == 0
    with open(out / "timeseries.csv") as handle:
        rows = list(csv.DictReader(handle))
    header = list(rows[0])
    assert header[:5] == ["t", "cabin_x", "cabin_y", "rope_w_at_cabin", "cabin_force"]
    assert header[-len(CARRIAGE_SIGNALS) :] == list(CARRIAGE_SIGNALS)
    assert float(rows[-1]["t"]) == pytest.approx(8.0)
    # the drive point has gone 48 m; the trolley follows it within the excursion
    assert float(rows[-1]["cabin_x"]) - float(rows[-1]["cabin_excursion"]) == pytest.approx(35.0 + 48.0, abs=1e-6)


def test_cli_short_carriage_run(tmp_path):
    out = tmp_path / "out"
    assert main(["mbs", "carriage", "--no-figures", "--set", "simulation.duration=0.05", "--out", str(out)]) == 0
    with open(out / "timeseries.csv") as handle:
        header = next(csv.reader(handle))
    assert header[-len(CARRIAGE_SIGNALS) :] == list(CARRIAGE_SIGNALS)


def test_a_drive_past_the_right_anchor_is_refused(tmp_path, capsys):
    # 35 m + 6 m/s x 11 s = 101 m: the vehicle would leave the rope, which the
    # multibody carriage does not model; refused before any solving (exit 2).
    code = main(["mbs", "carriage", "--set", "simulation.duration=11", "--out", str(tmp_path / "out")])
    assert code == 2
    assert "simulation.duration" in capsys.readouterr().err


def test_a_rear_wheel_off_the_rope_is_refused(tmp_path, capsys):
    code = main(["mbs", "carriage", "--set", "cabin.position=0.2", "--out", str(tmp_path / "out")])
    assert code == 2
    assert "cabin.position" in capsys.readouterr().err


def test_the_drive_point_follows_the_ramp():
    # drive = "ramp": the drive point (trolley x less the excursion) is at
    # position + x_d(t) at every output time; the towing force, which must
    # accelerate the vehicle (M = 360 kg) at v / T = 3 m/s^2, stays below twice
    # M v / T (a suddenly applied acceleration overshoots at most 2x) over the
    # first 0.2 s, where the step drive's is above 3x that (measured 757 N, 7442 N).
    ramp = load_scenario(
        "carriage", [*RIGID, "cabin.drive=ramp", "cabin.ramp_time=1", "cabin.speed=3", "simulation.duration=1.5"]
    )
    run = simulate(ramp)
    drive = run.cabin_x - run.extra["cabin_excursion"]
    expected = ramp.cabin.position + np.array([carriage.drive_offset(ramp.cabin, t) for t in run.t])
    assert np.max(np.abs(drive - expected)) < 1e-9
    c = ramp.cabin
    pull = (c.trolley_mass + c.bearing_mass + c.mass) * c.speed / c.ramp_time
    step = simulate(load_scenario("carriage", [*RIGID, "cabin.speed=3", "simulation.duration=0.2"]))
    early = np.max(np.abs(run.extra["towing_force"][run.t <= 0.2]))
    print(f"largest towing force in 0.2 s: ramp {early:.0f} N, step {np.max(step.extra['towing_force']):.0f} N")
    assert early < 2 * pull
    assert np.max(np.abs(step.extra["towing_force"])) > 3 * 2 * pull


def test_ramp_drive_reaches_speed_over_ramp_time():
    cabin = load_scenario("carriage", ["cabin.drive=ramp", "cabin.ramp_time=2"]).cabin
    assert carriage.drive_offset(cabin, 0.0) == 0.0
    assert carriage.drive_offset(cabin, 1.0) == pytest.approx(0.5 * 6.0 * 1.0 / 2.0)
    assert carriage.drive_offset(cabin, 4.0) == pytest.approx(6.0 * (4.0 - 1.0))
    step = load_scenario("carriage").cabin
    assert carriage.drive_offset(step, 2.0) == pytest.approx(12.0)
