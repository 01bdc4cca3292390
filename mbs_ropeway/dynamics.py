"""The dynamic run: from the static equilibrium, carriage driven at cabin.speed.

The run is one Exudyn solve, or two when the cabin reaches the right anchor
before the end: the first ends on the last step with the carriage still on
the rope, then the sliding joint is switched off, the carriage parked and
the rope runs on alone. Several cabins: one more solve for each cabin that
leaves within the run, each segment starting where a cabin has left.
"""

from __future__ import annotations

import math
import time

import exudyn as exu
import numpy as np

from mbs_ropeway import carriage, integrators, signals
from mbs_ropeway.cabin import CabinItems, suspension_at
from mbs_ropeway.static import restart_from_current, settle, static_result
from mbs_ropeway.system import System
from ropeway_spec.results import DynamicResult, output_times
from ropeway_spec.scenario import Scenario


def simulate(scenario: Scenario, progress=None, disturbance: carriage.Disturbance | None = None) -> DynamicResult:
    """Static equilibrium, then the dynamic run (contract of ropeway_spec.results);
    ``disturbance`` moves a carriage's bearing and cabin from it at the start (tests)."""
    start = time.perf_counter()
    system, info = settle(scenario)
    static = static_result(system, time.perf_counter() - start, info)
    start_motion(system, disturbance)
    # a counterweight end sits millimetres short of L: the carriage leaves there
    rope_end = scenario.rope.span + min(0.0, static.extra["right_end_shift_m"])
    leaves = [_leave_step_time(scenario, rope_end, items.index) for items in system.cabins]
    records, stats = [], []
    # the run ends at the last output time: a duration between outputs would put every
    # step, and so every stored row, off the output grid
    duration, half_step = float(output_times(scenario)[-1]), 0.5 * scenario.mbs.step
    bounds = [0.0, *sorted({t for t in leaves if t < duration}), duration]
    segments = [(t0, t1) for t0, t1 in zip(bounds[:-1], bounds[1:]) if t1 - t0 > half_step]
    released: set[int] = set()
    for t0, t1 in segments:
        for k, items in enumerate(system.cabins):
            if t0 >= leaves[k] and k not in released:
                _release_cabin(system, items)
                released.add(k)
        stats.append(_run(system, t0, t1, _each_step(system, released, progress)))
        records.append(signals.sensor_records(system))
    outputs = signals.dynamic_signals(system, records, output_times(scenario), leaves)
    solver = {
        "name": f"exudyn {scenario.mbs.integrator}",
        "step_s": scenario.mbs.step,
        "elements": len(system.rope.elements),
        "spectral_radius": scenario.mbs.spectral_radius,
        "newton_rtol": scenario.mbs.newton_rtol,
        "segments": stats,
        "exudyn_version": exu.__version__,
    }
    return DynamicResult(model="mbs", static=static, wall_time_s=time.perf_counter() - start, solver=solver, **outputs)


#: A "mass" cabin leaves the rope this far before its end, m: its carriage carries the cabin's mass onto
#: a rope piece whose stiffness grows without bound at the anchor (the rope under it moved at 2.3 m/s on
#: battery4's last step), and the step after it left failed Newton in 4 of 6 trials within the last
#: centimetre; 5 cm: 12 of 12 solved. The validation's checks end 5 m before the anchor.
MASS_LEAVE_MARGIN = 0.05


def _leave_step_time(scenario: Scenario, rope_end: float, index: int = 0) -> float:
    """Time of the last step with cabin ``index``'s carriage on the rope (before
    ``rope_end``, m; a "mass" cabin MASS_LEAVE_MARGIN before it), s; inf if it stays."""
    cabin = scenario.cabins[index]
    if cabin.load == "mass":
        rope_end -= MASS_LEAVE_MARGIN
    if cabin.position >= rope_end:
        return 0.0
    if cabin.speed <= 0:
        return math.inf
    h = scenario.mbs.step
    return math.floor((rope_end - cabin.position) / scenario.horizontal_speeds[index] / h + 1e-9) * h


def start_motion(system: System, disturbance: carriage.Disturbance | None = None) -> None:
    """The equilibrium now in ``system`` as the start of the run, the drive
    switched on (a carriage: optionally disturbed, see simulate)."""
    _start_motion(system)
    if system.carriage is not None:
        carriage.start_motion(system.mbs, system.scenario, system.carriage, disturbance)


def _start_motion(system: System) -> None:
    """Static state as the initial state; the carriage moving at dx/dt = v (cabin.speed along the chord)
    along the static rope (dy/dt = v w'), a sprung cabin at v in x and at
    rest in y relative to the chord (dy/dt = v h / L, 0 on a level span; as the
    Galerkin model starts it), a "mass" cabin on its tie with its carriage; the drive switched to dx/dt = v."""
    mbs = system.mbs
    restart_from_current(mbs)
    if not system.cabins:
        return
    velocities = np.zeros(mbs.systemData.ODE2Size())
    for cabin in system.cabins:
        speed = system.scenario.horizontal_speeds[cabin.index]
        slope = signals.rope_slope_at(system, cabin.x0)
        first = mbs.GetNodeODE2Index(cabin.carriage)
        velocities[first : first + 2] = [speed, speed * slope]
        if cabin.cabin is not None:  # a "mass" cabin on its tie moves with its carriage
            rising = slope if system.scenario.cabins[cabin.index].load == "mass" else system.scenario.rope.chord_slope
            first = mbs.GetNodeODE2Index(cabin.cabin)
            velocities[first : first + 2] = [speed, speed * rising]
    mbs.systemData.SetODE2Coordinates_t(velocities, exu.ConfigurationType.Initial)
    for cabin in system.cabins:
        speed = system.scenario.horizontal_speeds[cabin.index]
        mbs.SetObjectParameter(cabin.drive, "velocityLevel", True)
        mbs.SetObjectParameter(cabin.drive, "offset", float(speed))


def _release_cabin(system: System, cabin: CabinItems) -> None:
    """Cabin ``cabin`` has left: joint off, carriage held where it is, loads kept (the state now is the start
    of the next segment)."""
    mbs = system.mbs
    data = mbs.systemData
    for kind in ("ODE2", "ODE2_t"):
        getter = data.GetODE2Coordinates if kind == "ODE2" else data.GetODE2Coordinates_t
        setter = data.SetODE2Coordinates if kind == "ODE2" else data.SetODE2Coordinates_t
        setter(getter(), exu.ConfigurationType.Initial)
    data.SetDataCoordinates(data.GetDataCoordinates(), exu.ConfigurationType.Initial)
    mbs.SetObjectParameter(cabin.joint, "activeConnector", False)
    y_now = float(mbs.GetNodeOutput(cabin.carriage, exu.OutputVariableType.Coordinates)[1])
    mbs.SetObjectParameter(cabin.park, "offset", y_now)
    mbs.SetObjectParameter(cabin.park, "activeConnector", True)


def _each_step(system: System, released: set[int], progress=None):
    """What runs before every step (t, s): each oscillator (or tied "mass") cabin's suspension set to its value in
    series with the mesh's missing point compliance (System.kink) where its carriage will be at the
    step's end (the material under it now, from its sliding joint, plus the step's travel along the
    rope: the rope slides over its rollers by centimetres, as much as a tower element's fifth), then
    ``progress(t)``. The cabins released before this segment are left out; none leaves within it."""
    springs = [c for c in system.cabins if c.spring is not None and c.index not in released]
    if system.kink is None or not springs:
        return progress
    mbs, scenario = system.mbs, system.scenario
    data = {c.index: mbs.GetObjectParameter(c.joint, "nodeNumber") for c in springs}
    along = {c.index: scenario.horizontal_speeds[c.index] * scenario.mbs.step for c in springs}

    def each(t: float) -> None:
        for c in springs:
            sliding = float(mbs.GetNodeOutput(data[c.index], exu.OutputVariableType.Coordinates)[1])
            x_ref = sliding / scenario.rope.chord_factor + along[c.index]
            mbs.SetObjectParameter(c.spring, "stiffness", suspension_at(scenario, system.kink, x_ref, c.index))
        if progress is not None:
            progress(t)

    return each


def _run(system: System, t0: float, t1: float, progress=None) -> dict:
    """One dynamic solve from t0 to t1 (``progress(t)`` called every step);
    returns its statistics."""
    settings = system.scenario.mbs
    ss = integrators.dynamic_settings(settings, t0, t1, write_period=_write_period(system.scenario, t0))
    integrators.solve_dynamic(system.mbs, ss, settings.integrator, progress)
    return {"t_start": t0, "t_end": t1, "steps": round((t1 - t0) / settings.step), **integrators.statistics(system.mbs)}


def _write_period(scenario: Scenario, t0: float) -> float:
    """Sensor write period of a segment starting at t0, s: the output step
    when the segment starts on the output grid (its rows then fall on the
    grid; storing every step cost 2 % of the run and twice the memory), else
    every step (the segment after the cabin leaves can start between outputs)."""
    out = scenario.simulation.output_step
    on_grid = abs(t0 / out - round(t0 / out)) < 1e-9
    return out if on_grid and not scenario.mbs.store_every_step else scenario.mbs.step
