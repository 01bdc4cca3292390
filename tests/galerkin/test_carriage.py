"""The carriage load (trolley, sprung bearing, swinging cabin) in the Galerkin formulation.

Held against the small-angle pendulum, against cableway.ode on a level rigid
rope, against energy conservation, and in modes (128 against 512, slow).
"""

import csv
import json
import math

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

from cableway import ode
from cableway.params import Cableway
from galerkin.model import integrate, offset_run, simulate, solve_static
from galerkin.signals import point_signals
from galerkin.static import equilibrium
from galerkin.system import build
from ropeway_spec.errors import ScenarioError
from ropeway_spec.results import CARRIAGE_SIGNALS
from ropeway_spec.scenario import check_run, load_scenario
from ropeway_xcheck.cli import main
from validation.filters import lowpass

M1, M2, M3, I3, HANGER = 50.0, 10.0, 300.0, 300.0, 2.0


def carriage_on_bare_string(*changes: str, solver: str = "DOP853"):
    """The carriage at rest on the bare string (no tower), drive at rest: overridden by ``changes``."""
    return load_scenario(
        "bare-string",
        [
            "cabin.load=carriage",
            "cabin.position=40",
            "cabin.speed=0",
            f"cabin.trolley_mass={M1}",
            f"cabin.bearing_mass={M2}",
            f"cabin.mass={M3}",
            f"cabin.cabin_inertia={I3}",
            f"cabin.hanger_length={HANGER}",
            "output.probes=[30.0]",
            f"galerkin.solver={solver}",
            *changes,
        ],
    )


def test_static_trolley_hangs_with_its_weight_and_the_spring_loaded_bearing():
    sc = load_scenario("carriage")
    static = solve_static(sc)
    system, state = equilibrium(build(sc))
    q = state.z[system.tower.dofs :]
    weight = (M1 + M2 + M3) * sc.simulation.gravity
    theta = math.atan2(q[2] - q[1], sc.cabin.trolley_wheelbase)
    tow = sc.cabin.towing_stiffness * (sc.cabin.position - q[0])
    # the wheels carry the weight less the pull's vertical part (the pull along the axis)
    assert static.cabin_force == pytest.approx(weight - tow * math.sin(theta), rel=1e-9)
    assert q[3] == pytest.approx((M2 + M3) * sc.simulation.gravity * math.cos(theta) / sc.cabin.bearing_stiffness)
    assert q[4] == 0.0
    # along the axis the pull holds the weight's share: tow = W sin(theta) less the wheels' rope forces' part
    assert tow == pytest.approx(weight * math.sin(theta), rel=3e-2)
    wheels = system.cabin.vehicle.wheels(q[0])
    points = np.append(state.contact_x, wheels), np.append(state.forces, -weight * np.array(system.cabin.shares))
    assert system.deflection(state.T, wheels, *points) == pytest.approx(q[1:3], abs=1e-12)  # each wheel on the rope
    assert static.cabin_x == q[0] and abs(q[0] - 35.0) < 2e-3


def test_wheels_share_the_weight_by_the_lever_rule_on_a_level_rope():
    """Off mid-span the level rope slopes under the trolley: the hinge, (r + u0) below the axis along its
    normal, sits (r + u0) sin(theta) along x from the trolley's centre (uphill: the normal below a sloping
    axis leans that way), so the uphill wheel carries more; the wheels b apart share the weight as levers
    about the hinge and the centre (the pull acts along the axis at the centre; cos(theta): the wheels
    carry the weight's part normal to the axis)."""
    sc = carriage_on_bare_string("cabin.position=25", "galerkin.modes=64")
    system, state = equilibrium(build(sc))
    q = state.z[system.tower.dofs :]
    b = sc.cabin.trolley_wheelbase
    theta = math.atan2(q[2] - q[1], b)
    shares = np.array(system.cabin.shares)
    arm = (sc.cabin.bearing_offset + q[3]) * math.sin(theta)  # the hinge's x from the centre (theta < 0 here)
    hung = (M2 + M3) / (M1 + M2 + M3)  # bearing and cabin hang at the hinge, the trolley at the centre
    lever = np.array([0.5 - hung * arm / b, 0.5 + hung * arm / b])  # rear, front
    print(f"theta {theta:.5f} rad, shares {shares}, lever rule {lever}")
    assert theta < -0.005 and shares[0] - shares[1] > 0.02  # the rear wheel uphill, the heavier
    # measured 4e-5 off: the wheels' rope forces lean by the rope's slope (sigma_k F_k along x)
    assert shares == pytest.approx(lever * math.cos(theta), abs=2e-4)


def test_modal_integrator_and_plain_series_are_refused():
    with pytest.raises(ScenarioError, match=r"^galerkin\.solver: .*carriage"):
        simulate(load_scenario("carriage", ["galerkin.solver=modal", "simulation.duration=0.01"]))
    with pytest.raises(ScenarioError, match=r"galerkin\.residual_flexibility"):
        check_run(load_scenario("carriage", ["galerkin.residual_flexibility=false"]), "galerkin")
    with pytest.raises(ScenarioError, match=r"cabin\.trolley_wheelbase: the Galerkin carriage needs two wheels"):
        check_run(load_scenario("carriage", ["cabin.trolley_wheelbase=0"]), "galerkin")


@pytest.mark.study  # the stiff towing spring that holds the trolley takes 255 s on a loaded machine: not in CI
def test_small_swing_has_the_compound_pendulum_period():
    """Level stiff rope, trolley held by a stiff towing spring, dampers off, 0.02 rad start."""
    sc = carriage_on_bare_string(
        "rope.tension=1e7",
        "cabin.towing_stiffness=1e7",
        "cabin.bearing_damping=0",
        "cabin.swing_damping=0",
        "galerkin.modes=4",
        "simulation.duration=4.2",
        "simulation.output_step=0.005",
        "galerkin.atol=1e-7",
        solver="RK45",
    )
    r = offset_run(sc, (0.0, 0.02))
    beta = r.extra["cabin_swing_angle"]
    down = np.flatnonzero((beta[:-1] > 0) & (beta[1:] <= 0))  # downward zero crossings, interpolated
    times = r.t[down] + beta[down] / (beta[down] - beta[down + 1]) * (r.t[1] - r.t[0])
    period = 2 * math.pi * math.sqrt((I3 + M3 * HANGER**2) / (M3 * sc.simulation.gravity * HANGER))
    # measured 9.4e-5 off: the towing spring lets the hinge move by m3 g beta / cs
    assert len(times) == 2 and np.diff(times)[0] == pytest.approx(period, rel=2e-4)
    assert np.abs(beta).max() == pytest.approx(0.02, rel=1e-3)


def test_level_rigid_rope_gives_the_cable_way_equations():
    """cableway.ode at alpha = 0 (w0 R = speed): every common signal within 0.5 % of its peak."""
    speed, start, duration = 6.0, 36.0, 4.0
    sc = carriage_on_bare_string(
        "rope.span=120",
        "rope.tension=4e9",
        "rope.mass_per_length=10",
        f"cabin.position={start}",
        f"cabin.speed={speed}",
        "galerkin.modes=4",
        f"simulation.duration={duration}",
        "simulation.output_step=0.01",
        "galerkin.rtol=1e-7",
        "galerkin.atol=1e-7",
        solver="Radau",  # the trolley on the stiff rope's tail rings at ~4000 rad/s: 1 s here, 70 s with LSODA
    )
    r = simulate(sc)
    cw = Cableway(alpha=0.0, w0=math.degrees(speed), R=1.0, duration=duration, output_step=0.01, rtol=1e-9, atol=1e-11)
    c = ode.simulate(cw)
    pairs = {
        "trolley travel": (r.cabin_x - start, c.s),
        "bearing deflection": (r.extra["cabin_bearing_deflection"], c.u),
        "swing angle": (r.extra["cabin_swing_angle"], np.radians(c.beta_deg)),
        "excursion": (r.extra["cabin_excursion"], c.excursion),
        "towing force": (r.extra["towing_force"], -cw.cs * c.excursion),
    }
    for name, (ours, theirs) in pairs.items():  # measured <= 6.3e-4 (the bearing: the rope's compliance in series)
        assert np.abs(ours - theirs).max() <= 5e-3 * np.abs(theirs).max(), name


def _rope_and_tail_energy(system, t, states) -> np.ndarray:
    """Modal kinetic + strain + gravity energy and the tail's 1/2 F R F, J (no tower)."""
    modes = system.modes
    T, _, V, _ = system.split(states)
    pf = point_signals(system, t, states)
    R = system.compliance(pf.x, pf.x, pf.phi, pf.phi)
    tail = 0.5 * np.einsum("ti,tij,tj->t", pf.forces, R, pf.forces)
    return 0.5 * (V**2 @ modes.mass) + 0.5 * (T**2 @ modes.stiffness) - T @ modes.gravity_load + tail


@pytest.mark.parametrize("rtol, height", [(1e-7, 0.0), (1e-10, 0.0), (1e-7, 10.0)])
def test_energy_is_conserved_with_dampers_off_and_the_drive_at_rest(rtol, height):
    # height: the right anchor's, m (an inclined chord: the trolley's gravity and the pull measured along it)
    sc = carriage_on_bare_string(
        f"rope.right_height={height}",
        "rope.damping=0",
        "cabin.bearing_damping=0",
        "cabin.swing_damping=0",
        "galerkin.modes=16",
        "simulation.duration=1.5",
        "simulation.output_step=0.00125",  # fine enough for the pull's work (below)
        f"galerkin.rtol={rtol}",
        "galerkin.atol=1e-13",
    )
    system, _, t, states, _ = integrate(sc, vehicle_offset=(0.05, 0.3))
    nt = system.tower.dofs
    _, z, _, zd = system.split(states)
    vehicle = system.cabin.vehicle
    # the pull along the axis is no potential force: the work of its excess power (2.7e-3 of the swing's
    # energy here) joins the balance, by Simpson's rule on the samples (it carries the trolley's bounce)
    excess = np.array([vehicle.tow_excess_power(ti, zi[nt:], vi[nt:]) for ti, zi, vi in zip(t, z, zd)])
    work = cumulative_simpson(excess, x=t, initial=0.0)
    energy = _rope_and_tail_energy(system, t, states) + vehicle.energy(z[:, nt:], zd[:, nt:]) - work
    swing = M3 * sc.simulation.gravity * HANGER * (1 - math.cos(0.3))  # the energy that moves
    drift = np.abs(energy - energy[0]).max() / swing
    # measured 6.3e-8 and 4.4e-9 at rtol 1e-7 and 1e-10 (DOP853): the integrator's error, then the quadrature's
    # of the pull's work (4e-6 with trapezoids on a 0.005 s grid, 2.6e-7 on 0.00125 s: it converges)
    assert drift < (3e-7 if rtol > 1e-8 else 2e-8)
    assert np.ptp(z[:, nt + 4]) > 0.5 and np.ptp(z[:, nt + 1]) > 1e-3  # the cabin swung, the trolley bounced


@pytest.mark.study  # the 512-mode run of the 8 s scenario takes 15-25 min of CPU: `pytest -m study`, not in CI
def test_128_modes_agree_with_512_within_one_percent():
    """The deflection under the trolley and the 20 Hz filtered sheave forces on the carriage scenario."""
    runs = {n: simulate(load_scenario("carriage", [f"galerkin.modes={n}"])) for n in (128, 512)}
    coarse, fine = runs[128], runs[512]
    w_err = np.abs(coarse.rope_w_at_cabin - fine.rope_w_at_cabin).max() / np.abs(fine.rope_w_at_cabin).max()
    f_fine = lowpass(fine.t, fine.sheave_forces)
    f_err = np.abs(lowpass(coarse.t, coarse.sheave_forces) - f_fine).max(axis=0) / np.abs(f_fine).max(axis=0)
    print(f"128 against 512 modes: w under the trolley {w_err:.2e}, filtered sheave forces {f_err}")
    assert w_err < 0.01 and np.all(f_err < 0.01), (w_err, f_err)


def test_cli_writes_the_carriage_signals(tmp_path):
    out = tmp_path / "run"
    sets = ["--set", "simulation.duration=0.1", "--set", "galerkin.modes=16", "--no-figures"]
    assert main(["galerkin", "carriage", *sets, "--out", str(out)]) == 0
    with open(out / "timeseries.csv") as handle:
        rows = list(csv.reader(handle))
    header = rows[0]
    assert header[:5] == ["t", "cabin_x", "cabin_y", "rope_w_at_cabin", "cabin_force"]
    assert header[-len(CARRIAGE_SIGNALS) :] == list(CARRIAGE_SIGNALS)
    table = np.array(rows[1:], dtype=float)
    # the weight 3531.6 N less the pull's vertical part (along the axis, 1.02 N at rest)
    assert np.all(np.isfinite(table)) and table[0, header.index("cabin_force")] == pytest.approx(3530.575, abs=1e-3)
    swing = json.loads((out / "summary.json").read_text())["carriage"]
    beta = table[:, header.index("cabin_swing_angle")]
    assert swing["peak_abs_swing_angle_rad"] == pytest.approx(np.abs(beta).max(), rel=1e-8)
    assert swing["swing_clearance_m"] == pytest.approx(HANGER * np.abs(np.sin(beta)).max(), rel=1e-8)
    ax = np.abs(table[:, header.index("cabin_acceleration_x")])
    assert swing["peak_abs_acceleration_x_m_s2"] == pytest.approx(ax.max(), rel=1e-8)


@pytest.mark.parametrize("drive, ramp", [("step", 0.0), ("ramp", 2.0)])
def test_drive_point_rests_then_moves_at_the_speed(drive, ramp):
    vehicle = build(load_scenario("carriage", [f"cabin.drive={drive}", "cabin.ramp_time=2"])).cabin.vehicle
    t = np.array([-1.0, 0.0, 1.0, 2.0, 3.0])
    moved = vehicle.drive(t) - 35.0
    if ramp:  # speed rising linearly over the ramp: 6 t^2 / (2 ramp), then 6 (t - ramp / 2)
        assert moved == pytest.approx([0.0, 0.0, 1.5, 6.0, 12.0])
    else:
        assert moved == pytest.approx([0.0, 0.0, 6.0, 12.0, 18.0])
    assert [vehicle._moved(float(s)) for s in t[2:]] == pytest.approx(moved[2:])  # the right-hand side's path
