"""The [galerkin] table of a scenario: the settings this formulation owns and checks."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ropeway_spec.limits import COPIES, FLOAT, Estimate, samples
from ropeway_spec.tomlio import one_of, positive

#: Integrator names: scipy's solve_ivp methods plus the model's own "modal"
#: (the keys of galerkin.integrators.INTEGRATORS; a test holds the two equal).
SOLVERS = ("RK45", "DOP853", "Radau", "BDF", "LSODA", "modal")
#: Implementations of the "modal" steps (galerkin.modal.run_modal).
KERNELS = ("numba", "numpy")
#: Directions of the rope's push on a roller's beam (galerkin.roller_push).
ROLLER_PUSH = ("vertical", "normal")
#: Laws of the rope's horizontal tension (galerkin.horizontal_tension).
HORIZONTAL_TENSION = ("constant", "stepped")


@dataclass(frozen=True)
class GalerkinSettings:
    """Settings of the Galerkin (sine-mode) formulation."""

    modes: int = 64
    """Number of sine modes N."""
    solver: str = "modal"
    """Integrator name, one of SOLVERS: "modal" (galerkin.modal, exact
    modal propagation with an order-8 Hermite hold of the point forces, fixed
    step) or a scipy solve_ivp method (adaptive, rtol/atol)."""
    rtol: float = 1.0e-6
    """Relative tolerance of the solve_ivp methods."""
    atol: float = 1.0e-9
    """Absolute tolerance of the solve_ivp methods, m (modal amplitudes)."""
    step: float = 4.0e-3
    """"modal" only: largest time step, s. The step used is the largest whole
    multiple or fraction of simulation.output_step not above this nor 1.3 over
    the frequency of the stiffest point spring (galerkin.modal.step_length)."""
    residual_flexibility: bool = True
    """Add the static compliance of the modes beyond N to the point forces
    (galerkin.residual): w(x) = phi(x)^T T + sum_j R(x, p_j) F_j in the force
    laws, the static solve and every output. false gives the plain truncated
    series, whose point compliance is too small by about L / (pi^2 S N)."""
    roller_push: str = "vertical"
    """Direction of the rope's push on the beams of a rocker or battery, one of ROLLER_PUSH.
    "vertical": F (0, -1) at each contact point (the string's own force; the earlier model).
    "normal": normal to the rope, F (tan t, -1), t the rope's slope at the contact (the
    mean of both sides), as a frictionless roller takes it and the multibody circle does:
    its horizontal part adds F tan t times the contact's height above each pivot to the
    beams' moments. The string itself keeps the vertical force (constant horizontal
    tension). The modal integrator takes "vertical" only (README, "Roller battery")."""
    horizontal_tension: str = "constant"
    """The rope's horizontal tension, one of HORIZONTAL_TENSION. "constant": rope.tension S
    throughout (the string about its chord). "stepped": as over frictionless rollers, H steps at
    each sheave by the horizontal part of its push normal to the rope, F tan t (the tension along
    the rope is continuous through it), with H = S in the last span (right_anchor "counterweight")
    or S the mean of both end spans' H ("fixed"); the steps are the static equilibrium's (the
    cabins at their start; the cabins hang vertically and do not step it) and stay fixed in the
    run (galerkin.modes, README "The stepped horizontal tension"). Needs roller_push = "normal" and a solve_ivp method."""
    kernel: str = "numba"
    """The implementation of the hot loop, one of KERNELS; the same equations either way.
    "modal": "numba" (galerkin.kernel) compiles the plain steps, "numpy"
    (galerkin.marcher.step) is the reference the tests hold it against. The
    solve_ivp methods: "numba" evaluates the right-hand side compiled
    (galerkin.rhs_kernel; not for the plain-series mass and the carriage),
    "numpy" with galerkin.system.RopeSystem.rhs, its reference. Machine code is
    cached on disk after the first run."""


def check(g: GalerkinSettings, scenario: Any) -> list[str]:
    """Every range problem of the [galerkin] table, each naming its dotted key."""
    problems = [] if g.modes >= 1 else [f"galerkin.modes: must be >= 1, got {g.modes}"]
    problems += one_of("galerkin.solver", g.solver, SOLVERS)
    problems += positive("galerkin.rtol", g.rtol)
    problems += positive("galerkin.atol", g.atol)
    problems += positive("galerkin.step", g.step)
    problems += one_of("galerkin.kernel", g.kernel, KERNELS)
    problems += one_of("galerkin.roller_push", g.roller_push, ROLLER_PUSH)
    problems += one_of("galerkin.horizontal_tension", g.horizontal_tension, HORIZONTAL_TENSION)
    return problems


def run_check(g: GalerkinSettings, scenario: Any) -> list[str]:
    """Rules that matter only when this formulation runs."""
    if "carriage" in scenario.cabin_loads and not g.residual_flexibility:
        return ["galerkin.residual_flexibility: the carriage's trolley rides on the tail of the modes; set it true"]
    if "carriage" in scenario.cabin_loads and scenario.cabin.trolley_wheelbase <= 0.0:
        # a guide turned with the slope at one point puts a couple on the string: no convergence
        return ["cabin.trolley_wheelbase: the Galerkin carriage needs two wheels (a wheelbase > 0)"]
    if g.roller_push == "normal" and g.solver == "modal":
        return ['galerkin.roller_push: the modal integrator takes the push vertical; "normal" needs a solve_ivp method']
    stepped = _stepped_problems(g, scenario)
    if stepped:
        return stepped
    cabins = len(scenario.cabins)
    if cabins > 1 and g.solver == "modal":
        return [
            f"galerkin.solver: the modal integrator carries one cabin; {cabins} cabins need a solve_ivp method "
            "(e.g. DOP853, LSODA)"
        ]
    if cabins > 1 and "mass" in scenario.cabin_loads and not g.residual_flexibility:
        return [
            "galerkin.residual_flexibility: several cabins carry the mass load on the tail of the modes (true); "
            "the plain series carries one"
        ]
    return []


def _stepped_problems(g: GalerkinSettings, scenario: Any) -> list[str]:
    """What galerkin.horizontal_tension = "stepped" does not carry."""
    if g.horizontal_tension != "stepped":
        return []
    key = "galerkin.horizontal_tension"
    if g.solver == "modal":
        return [f'{key}: the modal integrator takes the tension constant; "stepped" needs a solve_ivp method']
    if g.roller_push != "normal":
        return [
            f'{key}: "stepped" takes the steps from the rollers\' normal pushes; set galerkin.roller_push = "normal"'
        ]
    if "carriage" in scenario.cabin_loads or ("mass" in scenario.cabin_loads and not g.residual_flexibility):
        return [
            f'{key}: "stepped" carries the force, oscillator and tail-mass cabins (not the carriage or the plain-series mass)'
        ]
    return []


#: solve_ivp methods that factor the dense Jacobian (a few n x n matrices).
IMPLICIT = ("Radau", "BDF", "LSODA")
#: Bytes per mode of the modal marcher's order-8 tables (about 700 floats).
MARCHER_BYTES = 6_000.0


def estimate(g: GalerkinSettings, scenario: Any, kind: str) -> list[Estimate]:
    """Memory, time steps and output samples of a run (see ropeway_spec.limits).

    Lower bounds for the adaptive solve_ivp methods (at least one step per
    output sample); "modal" steps at most galerkin.step and at most the output step.
    """
    out, sim = scenario.output, scenario.simulation
    n = g.modes + 5  # modes and at most five body coordinates (the rocker and the carriage's five)
    memory = FLOAT * COPIES * n * (out.static_points + out.map_points + len(out.probes) + 16)
    memory += MARCHER_BYTES * n + (FLOAT * 5 * n * n if g.solver in IMPLICIT else 0.0)
    if kind == "static":
        return [Estimate("memory", memory, "galerkin.modes, output.static_points")]
    nt = samples(sim.duration, sim.output_step)
    memory += FLOAT * COPIES * nt * (2 * n + out.map_points + len(out.probes) + 16)
    modal = g.solver == "modal"
    steps = sim.duration / g.step if modal else nt
    return [
        Estimate("memory", memory, "galerkin.modes, simulation.duration/output_step, output.map_points"),
        Estimate("steps", steps, "simulation.duration/" + ("galerkin.step" if modal else "output_step")),
        Estimate("samples", nt, "simulation.duration/output_step"),
    ]
