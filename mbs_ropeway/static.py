"""Static equilibrium: Exudyn's static solve from the start shape above the
sheaves, the pretension correction of a fixed anchor, and the checks that
refuse a wrong equilibrium or an unstable rocker."""

from __future__ import annotations

import math
import time

import exudyn as exu
import numpy as np

from mbs_ropeway import carriage, geometry, integrators, shape, signals, supports
from mbs_ropeway.rope import set_prestrain
from mbs_ropeway.system import System, build
from ropeway_spec.errors import ScenarioError, SolverError
from ropeway_spec.results import StaticResult, static_grid
from ropeway_spec.scenario import Scenario

#: Pretension corrections allowed for a fixed anchor (two or three suffice).
MAX_PRETENSION_STEPS = 8
#: A rocker turned further than this from the chord (level on a level span) has no useful equilibrium, rad.
MAX_ROCKER_ANGLE = 0.2
#: Most rebuilds that move the hinges onto their touching points (:func:`settle`); two suffice.
SETTLE_PASSES = 4
#: Hinge offset (reference x) below which a hinge counts as settled, in sheave radii: 1e-3 r (0.25 mm
#: on the line) lies well inside half the kink angle times r (1.3-1.6 mm there), within which the
#: centre's foot lies inside both segments at the hinge and each is pushed along its own normal.
SETTLE_RTOL = 1.0e-3
#: Largest stiffening of the rims' contacts from one static solve to the next (rim_ramp).
RIM_RAMP = 10.0


def solve_static(scenario: Scenario) -> StaticResult:
    """The static equilibrium with the cabin at cabin.position (contract of
    ropeway_spec.results)."""
    start = time.perf_counter()
    system, info = settle(scenario)
    return static_result(system, time.perf_counter() - start, info)


def settle(scenario: Scenario) -> tuple[System, dict]:
    """The system in static equilibrium with every hinge where the rope touches its sheave; returns
    (system, solver information).

    The mesh puts each hinge on the material of the start string's contact point
    (geometry.material_map), but the rope stretches as its tension changes over the sheaves and
    the beams turn from their start angle: settled, a hinge lies up to 4 cm beside the point where
    the rope's normal passes through its sheave's centre (the built-in line). A sheave pushes
    from its centre to the hinge, so its push then leans off the rope's normal and the rope's
    tension steps across it as over a sheave with friction. With mbs.settle_hinges each pass
    moves every hinge's material by its offset (signals.hinge_offsets) and solves again from the
    settled state resampled on the new mesh, until the offsets are within SETTLE_RTOL of the
    sheave radius (two passes on the line: 42 mm, 2.7 mm, 0.1 mm).
    """
    system = build(scenario)
    info = equilibrate(system, checks=False)
    shift, passes = np.zeros(scenario.sheave_count), 0
    if scenario.mbs.settle_hinges and scenario.mbs.sheave_hinges and len(shift):
        radii = np.concatenate([np.full(t.sheave_count, t.sheave_radius) for t in scenario.towers])
        offsets = signals.hinge_offsets(system)
        while np.max(np.abs(offsets) / radii) > SETTLE_RTOL:
            if passes == SETTLE_PASSES:
                raise SolverError(
                    f"mbs.settle_hinges: a hinge is still {np.max(np.abs(offsets)) * 1e3:.3g} mm from its "
                    f"sheave's touching point after {SETTLE_PASSES} passes"
                )
            shift, passes = shift + offsets, passes + 1
            system = _rebuilt(system, shift)
            corrections = info["pretension_corrections"]
            info = equilibrate(system, checks=False)
            info["pretension_corrections"] += corrections  # over every pass
            offsets = signals.hinge_offsets(system)
        info["hinge_offset_max_m"] = float(np.max(np.abs(offsets)))
    info["hinge_passes"] = passes
    _check(system, integrators.static_settings(scenario.mbs))
    return system, info


def _rebuilt(previous: System, shift: np.ndarray) -> System:
    """The system rebuilt with the hinges' materials shifted by ``shift`` (m), started from
    ``previous``'s equilibrium with its reference strain."""
    system = build(previous.scenario, (previous, shift))
    if previous.rope.prestrain != system.rope.prestrain:
        set_prestrain(system.mbs, system.rope, previous.rope.prestrain)
    return system


def equilibrate(system: System, checks: bool = True) -> dict:
    """Solve the static equilibrium in place; returns solver information. ``checks``: refuse a wrong
    equilibrium or an unstable rocker (:func:`settle` checks its last pass only)."""
    scenario = system.scenario
    ss = integrators.static_settings(scenario.mbs)
    _solve(system, ss)
    steps = 0
    if scenario.rope.right_anchor == "fixed":
        steps = _match_pretension(system, ss)
    _check_above_sheaves(system)
    if checks:
        _check(system, ss)
    return {"pretension_corrections": steps, "prestrain": system.rope.prestrain}


def _check(system: System, ss) -> None:
    """Refuse a tipped, lifted or unstable rocker or battery beam."""
    for tower, support in enumerate(system.scenario.towers):
        if support.type == "rocker":
            _check_rocker(system, ss, tower)
        if support.type == "battery":
            _check_battery(system, ss, tower)


def _solve(system: System, ss) -> None:
    try:
        _solve_stiff(system, ss)
    except SolverError as exc:
        turning = [i for i, t in enumerate(system.scenario.towers) if t.turns]
        if len(turning) == 1 and system.scenario.towers[turning[0]].type == "rocker":
            key = system.scenario.tower_key(turning[0])
            raise ScenarioError(_rocker_message(f"the static solve found no equilibrium ({exc})", key)) from None
        if turning:  # batteries or several turning towers: name each one's geometry keys
            keys = [system.scenario.tower_key(i) for i in turning]
            names = ", ".join(
                f"{k}.level" if system.scenario.towers[i].type == "battery" else f"{k}.axle_height"
                for k, i in zip(keys, turning)
            )
            raise ScenarioError(
                f"{keys[0] if len(keys) == 1 else 'support'}: the multibody static solve found no equilibrium "
                f"of the turning beams ({names} and the pivots as given; or a start too far from it): {exc}"
            ) from None
        raise


def _solve_stiff(system: System, ss) -> None:
    """Exudyn's static solve; with rims (mbs.rim_factor > 0) at the rims' stiff contacts. Their
    contacts are built at the linings' own stiffness (supports.stiffen_rims' factor 1) and stiffened
    here; where Newton fails from the start state at once, the contacts are stiffened from there
    step by step instead (:func:`rim_ramp`, each solve from the last one's equilibrium)."""
    factor = system.scenario.mbs.rim_factor
    if factor <= 0:
        integrators.solve_static(system.mbs, ss)
        return
    stiffened = supports.rim_stiffness(system.mbs, system.scenario, system.towers) >= factor  # a re-solve
    supports.stiffen_rims(system.mbs, system.scenario, system.towers, factor)
    try:
        integrators.solve_static(system.mbs, ss)
    except SolverError:
        if stiffened:
            raise
        for i, stiffer in enumerate(rim_ramp(factor)):
            supports.stiffen_rims(system.mbs, system.scenario, system.towers, stiffer)
            if i:
                restart_from_current(system.mbs)
            integrators.solve_static(system.mbs, ss)


def rim_ramp(factor: float) -> list[float]:
    """The contact stiffness factors of the stepped static solves with rims: from the contacts as
    built (1) up to ``factor``, each at most RIM_RAMP times the last. Solved stiff at once from
    the start shape, the line's static Newton failed at some meshes (0.25 m at the towers with
    mbs.rim_factor = 100, or 220 elements with 0.05 m), and these steps solve it; the other way
    round, its fixed-anchor variant solves at once and fails in these steps (a solve restarted
    from an equilibrium of the softer contacts)."""
    steps = max(1, math.ceil(math.log(factor) / math.log(RIM_RAMP) - 1e-9))
    return [factor ** (i / steps) for i in range(steps + 1)]


def restart_from_current(mbs) -> None:
    """Make the current state (coordinates and contact data) the initial state."""
    data = mbs.systemData
    data.SetODE2Coordinates(data.GetODE2Coordinates(), exu.ConfigurationType.Initial)
    data.SetDataCoordinates(data.GetDataCoordinates(), exu.ConfigurationType.Initial)


def _match_pretension(system: System, ss) -> int:
    """Correct the reference strain until the mean horizontal tension of the
    two anchors is rope.tension within mbs.pretension_rtol (secant steps,
    start slope -EA).

    The two anchors' horizontal tensions differ physically: the rope's
    tension is continuous over a frictionless sheave, so its horizontal part
    changes by T (cos a_right - cos a_left) at each kink (1.7e-4 S on level 1
    with its cabin, 1.2e-5 S without). One reference strain can set one
    value; the mean puts both ends within half that difference of S.
    """
    rope, mbs = system.scenario.rope, system.mbs
    slope = -rope.axial_stiffness
    eps, error = system.rope.prestrain, _mean_horizontal_tension(system) - rope.tension
    for step in range(MAX_PRETENSION_STEPS):
        if abs(error) <= system.scenario.mbs.pretension_rtol * rope.tension:
            return step
        new_eps = eps - error / slope
        set_prestrain(mbs, system.rope, new_eps)
        restart_from_current(mbs)
        _solve(system, ss)
        new_error = _mean_horizontal_tension(system) - rope.tension
        if new_error != error:
            slope = (new_error - error) / (new_eps - eps)
        eps, error = new_eps, new_error
    raise SolverError(
        f"fixed anchor: the mean horizontal tension stayed {error:+.1f} N from rope.tension "
        f"after {MAX_PRETENSION_STEPS} pretension corrections"
    )


def _mean_horizontal_tension(system: System) -> float:
    """Mean of the left and right anchors' horizontal tensions now, N."""
    forces = signals.anchor_forces(system)
    return 0.5 * (forces["horizontal_tension_left_N"] + forces["horizontal_tension_right_N"])


def _check_above_sheaves(system: System) -> None:
    """Refuse an equilibrium with the rope below a sheave's centre (the
    wrong solution a rope started inside a sheave converges to), or above a
    hold-down roller's (support.side = "below": a rope resting on top of it)."""
    ends = signals.element_ends(system)
    rope, first = system.rope, 0
    for tower, support in enumerate(system.scenario.towers):
        _, centres = signals.tower_state(system, tower)
        key, radius = system.scenario.tower_key(tower), support.sheave_radius
        for k, centre in enumerate(centres):
            i = first + k
            w = float(shape.deflection(ends, rope.lengths, rope.x_ref, centre[:1], rope.chord_slope)[0])
            if support.side == "below" and w > centre[1] - 0.5 * radius:
                raise ScenarioError(
                    f"{key}.side: the rope rests above hold-down roller {i + 1} (at x = {centre[0]:.4g} m it is at "
                    f"y = {w:.4g} m, the roller's centre at {centre[1]:.4g} m); raise the roller or use "
                    f'{key}.side = "above"'
                )
            if support.side == "above" and w < centre[1] + 0.5 * radius:
                raise SolverError(
                    f"static equilibrium is wrong: the rope at x = {centre[0]:.3f} m (y = {w:.4f} m) "
                    f"lies inside or below sheave {i + 1} (centre y = {centre[1]:.4f} m)"
                )
        first += len(centres)


def _rocker_message(why: str, key: str = "support") -> str:
    return (
        f"{key}: the rocker has no stable equilibrium with {key}.axle_height, {key}.body_mass, "
        f"{key}.sheave_mass, {key}.half_spacing and {key}.pivot as given: {why}"
    )


def _check_rocker(system: System, ss, tower: int = 0) -> None:
    """Refuse a rocker tipped over, off the rope, or balanced in an unstable
    equilibrium (Newton finds those too)."""
    key = system.scenario.tower_key(tower)
    angle = float(signals.tower_state(system, tower)[0][0])
    if abs(angle - geometry.start_angle(system.scenario, system.scenario.towers[tower])) > MAX_ROCKER_ANGLE:
        raise ScenarioError(_rocker_message(f"it turns to {angle:.3f} rad", key))
    if max(signals.sheave_forces(system, tower)) <= 0:
        raise ScenarioError(_rocker_message("the rope is off both sheaves", key))
    stiffness = rocker_stiffness(system, ss, angle, lock=system.towers[tower].lock)
    if not stiffness > 0:
        raise ScenarioError(
            _rocker_message(
                f"its equilibrium at {angle:.4g} rad is unstable (rotational stiffness {stiffness:.3g} N m/rad)", key
            )
        )


def _check_battery(system: System, ss, tower: int = 0) -> None:
    """Refuse a battery with a beam tipped over, off the rope, or a beam that does not
    return when turned alone (the others free; the diagonal of the stiffness)."""
    key = system.scenario.tower_key(tower)
    angles = signals.tower_state(system, tower)[0]
    message = f"{key}: the battery has no stable equilibrium with {key}.level and {key}.pivot as given: {{}}"
    off = np.abs(angles - geometry.start_angle(system.scenario, system.scenario.towers[tower]))
    if np.max(off) > MAX_ROCKER_ANGLE:
        raise ScenarioError(message.format(f"a beam turns to {angles[np.argmax(off)]:.3f} rad"))
    if max(signals.sheave_forces(system, tower)) <= 0:
        raise ScenarioError(message.format("the rope is off every roller"))
    for j, (lock, angle) in enumerate(zip(system.towers[tower].locks, angles)):
        stiffness = rocker_stiffness(system, ss, float(angle), lock=lock)
        if not stiffness > 0:
            raise ScenarioError(
                message.format(f"beam {j + 1} is unstable (rotational stiffness {stiffness:.3g} N m/rad)")
            )


def rocker_stiffness(system: System, ss, angle: float, delta: float = 1.0e-4, lock: int | None = None) -> float:
    """Moment needed to hold the rocker (or the beam of ``lock``) turned by ``delta`` from its
    equilibrium, over delta, N m/rad (rope and cabin in equilibrium around
    it); positive for a stable rocker. The state is restored afterwards. Default: the first
    tower's rocker lock."""
    mbs, lock = system.mbs, system.towers[0].lock if lock is None else lock
    data = mbs.systemData
    saved = (data.GetODE2Coordinates(), data.GetDataCoordinates())
    mbs.SetObjectParameter(lock, "offset", float(angle + delta))
    mbs.SetObjectParameter(lock, "activeConnector", True)
    restart_from_current(mbs)
    try:
        integrators.solve_static(mbs, ss)
        moment = signals.STATIC_SIGN * float(mbs.GetObjectOutput(lock, exu.OutputVariableType.Force))
    finally:
        mbs.SetObjectParameter(lock, "activeConnector", False)
        data.SetODE2Coordinates(saved[0], exu.ConfigurationType.Initial)
        data.SetDataCoordinates(saved[1], exu.ConfigurationType.Initial)
        integrators.solve_static(mbs, ss)
    return -moment / delta


def static_result(system: System, wall_time: float, info: dict) -> StaticResult:
    """The StaticResult of the system's current (equilibrium) state."""
    scenario = system.scenario
    ends = signals.element_ends(system)
    angle, _ = signals.support_state(system)
    points = signals.contact_points(system)
    first = scenario.cabins[0]
    cabin_x = first.position if first.load != "none" else np.nan
    extra_x = list(points[:, 0])
    forces_now = np.zeros(len(scenario.cabins))  # each cabin's force on the rope (0 off the rope)
    for cab in system.cabins:
        joint = signals.STATIC_SIGN * np.asarray(system.mbs.GetObjectOutput(cab.joint, exu.OutputVariableType.Force))
        forces_now[cab.index] = float(signals.cabin_force(joint))
        extra_x.append(scenario.cabins[cab.index].position)
    cabin_force = float(forces_now[0])
    several = len(scenario.cabins) > 1
    if system.carriage is not None:  # the trolley's x: the drive point rests at cabin.position
        cabin_x, force = carriage.static_state(system.mbs, system.carriage)
        cabin_force = signals.STATIC_SIGN * force
        extra_x.append(cabin_x)
    x = static_grid(scenario, extra_x)
    w = shape.deflection(ends, system.rope.lengths, system.rope.x_ref, x, system.rope.chord_slope)
    forces = signals.sheave_forces(system)
    extra = {k: float(v) for k, v in signals.anchor_forces(system).items()}
    for i, items in enumerate(system.towers):
        if items.joint is not None:  # one tower: rocker_joint_force_*; several: tower<i>_joint_force_* (1-based)
            joint = signals.STATIC_SIGN * np.asarray(
                system.mbs.GetObjectOutput(items.joint, exu.OutputVariableType.Force)
            )
            name = "rocker" if len(system.towers) == 1 else f"tower{i + 1}"
            extra.update({f"{name}_joint_force_x_N": float(joint[0]), f"{name}_joint_force_y_N": float(joint[1])})
    extra.update(
        {
            "cabin_rope_force_N": cabin_force,
            **{f"cabin{k + 1}_rope_force_N": float(f) for k, f in enumerate(forces_now) if several},
            "reference_axial_strain": info["prestrain"],
            "right_end_shift_m": float(ends[1][-1, 0] - scenario.rope.span),
        }
    )
    solver = {
        "name": "exudyn SolveStatic",
        "static_rtol": scenario.mbs.static_rtol,
        "load_steps": scenario.mbs.static_load_steps,
        "stabilizer": scenario.mbs.static_stabilizer,
        "elements": len(system.rope.elements),
        "exudyn_version": exu.__version__,
        **info,
    }
    return StaticResult(
        model="mbs",
        x=x,
        w=w,
        rocker_angle=angle,
        sheave_forces=forces,
        sheave_points=points,
        cabin_x=cabin_x,
        cabin_force=cabin_force,
        wall_time_s=wall_time,
        solver=solver,
        extra=extra,
        beam_angles=signals.beam_angles(system),
        right_height=scenario.rope.right_height,
        cabins_x=np.array([c.position for c in scenario.cabins]) if several else np.zeros(0),
        cabins_force=forces_now if several else np.zeros(0),
    )
