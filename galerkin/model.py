"""The two entry points of the Galerkin formulation (contract: ropeway_spec.results)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from galerkin import static as static_solver
from galerkin.integrators import INTEGRATORS
from galerkin.signals import cabin_signals, carriage_signals, point_signals
from galerkin.static import StaticState, point_load
from galerkin.system import RopeSystem, build
from ropeway_spec.errors import ScenarioError, SolverError
from ropeway_spec.results import DynamicResult, StaticResult, cabin_stack, map_grid, output_times, static_grid
from ropeway_spec.scenario import Scenario

MODEL = "galerkin"


def solve_static(scenario: Scenario) -> StaticResult:
    """Static equilibrium with the cabin at cabin.position (see galerkin.static)."""
    start = time.perf_counter()
    system, state = static_solver.equilibrium(build(scenario))
    return _static_result(scenario, system, state, time.perf_counter() - start)


def simulate(scenario: Scenario, progress: Callable[[float], None] | None = None) -> DynamicResult:
    """Dynamic run from the static equilibrium on the output grid of ropeway_spec.results."""
    start = time.perf_counter()
    system, static, t, states, stats = integrate(scenario, progress)
    return _dynamic_result(scenario, system, static, t, states, stats, start)


def integrate(
    scenario: Scenario,
    progress: Callable[[float], None] | None = None,
    vehicle_offset: tuple[float, float] = (0.0, 0.0),
) -> tuple[RopeSystem, StaticResult, np.ndarray, np.ndarray, dict[str, Any]]:
    """The run's system, equilibrium, output times and states (see galerkin.system) and statistics.

    ``vehicle_offset``: the carriage's (u, beta) start displaced from the
    equilibrium by this much (m, rad), at rest (tests: free swing, energy).
    """
    start = time.perf_counter()
    settings = scenario.galerkin
    system = build(scenario)
    if settings.solver == "modal":
        _check_modal(system)
    system, state = static_solver.equilibrium(system)
    static = _static_result(scenario, system, state, time.perf_counter() - start)
    t = output_times(scenario)
    y0 = np.concatenate([state.T, state.z, np.zeros(system.n + system.nz)])
    if system.cabins[0].vehicle is not None:
        y0[system.n + system.nz - 2 : system.n + system.nz] += vehicle_offset
    for i, cab in enumerate(system.cabins):  # a tail mass starts with the rope point's vertical speed
        if cab.sprung and cab.load == "mass" and cab.on_rope(0.0):
            y0[2 * system.n + system.nz + system.cabin_dof(i)] = cab.speed * system.slope(
                state.T, cab.start, *point_load(system, state.contact_x, state.forces)
            )
    states, stats = INTEGRATORS[settings.solver](system, y0, t, settings, progress)
    if not np.all(np.isfinite(states)):
        raise SolverError(f"galerkin.solver {settings.solver}: the solution is not finite")
    return system, static, t, states, stats


#: The modal integrator's refusal of galerkin.roller_push = "normal" (galerkin.settings.run_check says the same).
MODAL_PUSH = 'galerkin.roller_push: the modal integrator takes the push vertical; "normal" needs a solve_ivp method'


def _check_modal(system: RopeSystem) -> None:
    """The modal integrator's reach: one tower (ScenarioError naming galerkin.solver otherwise), its sheaves
    under the rope, at most one turning beam, one cabin, no carriage, the rope's push vertical."""
    if system.normal_push:
        raise ScenarioError(MODAL_PUSH)
    if len(system.cabins) > 1:
        raise ScenarioError(
            f"galerkin.solver: the modal integrator carries one cabin; {len(system.cabins)} cabins need a "
            "solve_ivp method (e.g. DOP853, LSODA)"
        )
    tower = system.towers.only
    if tower.side < 0:
        raise ScenarioError(
            'galerkin.solver: the modal integrator carries sheaves under the rope; support.side = "below" '
            "needs a solve_ivp method (e.g. DOP853, LSODA)"
        )
    if tower.tree is not None:
        raise ScenarioError(
            "galerkin.solver: the modal integrator carries one turning beam (a rocker or a one-level battery); "
            f"a battery of {(tower.tree.beams + 1).bit_length() - 1} levels needs a solve_ivp method (e.g. DOP853, LSODA)"
        )
    if system.cabin.vehicle is not None:
        raise ScenarioError(
            "galerkin.solver: the modal integrator does not carry the carriage; use a solve_ivp method (e.g. DOP853)"
        )


def offset_run(scenario: Scenario, vehicle_offset: tuple[float, float]) -> DynamicResult:
    """:func:`simulate` from the carriage's equilibrium displaced by (u, beta) (m, rad), at rest; tests only."""
    start = time.perf_counter()
    system, static, t, states, stats = integrate(scenario, vehicle_offset=vehicle_offset)
    return _dynamic_result(scenario, system, static, t, states, stats, start)


def _solver_info(scenario: Scenario, system: RopeSystem, state: StaticState) -> dict:
    g = scenario.galerkin
    info = {
        "modes": g.modes,
        "residual_flexibility": g.residual_flexibility,
        "static_residual": state.residual,
        "static_residual_tol": static_solver.RESIDUAL_TOL,
        "static_contact_solves": state.evaluations,
    }
    steps = system.modes.steps
    if steps is not None:  # the stepped tension, left to right (N) and where it steps (m)
        info["horizontal_tension_N"] = steps.values.tolist()
        info["tension_steps_x_m"] = steps.breaks.tolist()
    return info


def _static_result(scenario: Scenario, system: RopeSystem, state: StaticState, wall: float) -> StaticResult:
    cabs, beams = system.cabins, system.towers.beam_index()
    starts = [c.start for c in cabs if c.present]
    cabin_x = cabs[0].start if cabs[0].present else np.nan
    x = static_grid(scenario, [*state.contact_x, *starts])
    extra = {f"sheave{i + 1}_displacement_m": float(state.z[dof]) for i, dof, _ in system.towers.sprung()}
    for i, cab in enumerate(cabs):
        if cab.load == "oscillator":  # one cabin: cabin_y_m; several: cabin<k>_y_m
            rest = float(state.z[system.cabin_dof(i)]) if cab.on_rope(0.0) else -cab.rest_offset
            extra["cabin_y_m" if len(cabs) == 1 else f"cabin{i + 1}_y_m"] = rest + float(
                system.chord(cab.position(0.0))
            )
    several = len(cabs) > 1
    # outputs are absolute heights: the chord added to the series about it
    return StaticResult(
        model=MODEL,
        x=x,
        w=system.deflection(state.T, x, *point_load(system, state.contact_x, state.forces)) + system.chord(x),
        rocker_angle=float(state.z[beams[0]]) if len(beams) else 0.0,
        sheave_forces=system.towers.signs * state.forces,  # magnitudes (hold-down rollers push down)
        sheave_points=np.column_stack([state.contact_x, state.contact_y + system.chord(state.contact_x)]),
        cabin_x=cabin_x,
        cabin_force=float(state.cabin_forces[0]) if several else state.cabin_force,
        wall_time_s=wall,
        solver=_solver_info(scenario, system, state),
        extra=extra,
        beam_angles=state.z[beams].copy(),
        right_height=scenario.rope.right_height,
        cabins_x=np.array([c.start for c in cabs]) if several else np.zeros(0),
        cabins_force=state.cabin_forces.copy() if several else np.zeros(0),
    )


def _dynamic_result(
    scenario: Scenario,
    system: RopeSystem,
    static: StaticResult,
    t: np.ndarray,
    states: np.ndarray,
    stats: dict[str, Any],
    start: float,
) -> DynamicResult:
    T = states[:, : system.n]
    pf = point_signals(system, t, states)
    forces = system.towers.signs * pf.forces[:, : system.towers.sheaves]  # magnitudes
    tracks = [cabin_signals(system, t, states, pf, i) for i in range(len(system.cabins))]
    cabin = tracks[0]
    probes = np.array(scenario.output.probes, dtype=float)
    map_x = map_grid(scenario)
    g = scenario.galerkin
    extra = {f"sheave{i + 1}_displacement_m": states[:, system.n + dof] for i, dof, _ in system.towers.sprung()}
    beams = system.n + system.towers.beam_index()
    if system.cabins[0].vehicle is not None:
        extra.update(carriage_signals(system, t, states))
    both = system.deflection(T, np.concatenate([probes, map_x]), pf.x, pf.forces, pf.phi)  # one pass for both
    probe_w, map_w = both[:, : len(probes)] + system.chord(probes), both[:, len(probes) :] + system.chord(map_x)
    return DynamicResult(
        model=MODEL,
        static=static,
        t=t,
        cabin_x=cabin["cabin_x"],
        cabin_y=cabin["cabin_y"],
        rope_w_at_cabin=cabin["rope_w_at_cabin"],
        rocker_angle=states[:, beams[0]] if len(beams) else np.zeros_like(t),
        sheave_forces=forces,
        cabin_force=cabin["cabin_force"],
        probe_x=probes,
        probe_w=probe_w,
        map_x=map_x,
        map_w=map_w,
        wall_time_s=time.perf_counter() - start,
        solver={"solver": g.solver, "rtol": g.rtol, "atol": g.atol, **static.solver, **stats},
        extra=extra,
        beam_angles=states[:, beams],
        cabins=cabin_stack(tracks) if len(tracks) > 1 else np.zeros((len(t), 0, 4)),
    )
