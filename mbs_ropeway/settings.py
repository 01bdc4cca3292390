"""The [mbs] table of a scenario: the settings this formulation owns and checks."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ropeway_spec.limits import COPIES, FLOAT, Estimate, samples
from ropeway_spec.tomlio import one_of, positive

#: Values of mbs.distributed_forces.
DISTRIBUTED_FORCES = ("generic", "per_element")
#: Mass of a sheave's rim with mbs.rim_factor > 0, kg, taken from the sheave's (mbs_ropeway.supports):
#: the lining's spring is massless in the Galerkin law; 1 kg between a 1e8 N/m contact and a 1e6 N/m
#: lining rings at 1.6 kHz, which the integrator's numerical damping takes out.
RIM_MASS = 1.0
#: Support types whose sheaves are no bodies (fixed to the ground, or none): their rims take no mass from them.
RIMS_MASSLESS = ("fixed", "none")
#: Integrator names (the keys of mbs_ropeway.integrators.INTEGRATORS; a test
#: holds the two equal). Kept here so that a scenario loads without Exudyn.
INTEGRATORS = ("generalized_alpha", "newmark")


@dataclass(frozen=True)
class MbsSettings:
    """Settings of the Exudyn multibody formulation (defaults converged for
    the reference scenario, see the README)."""

    elements: int = 200
    """Number of ANCF cable elements over the span (nodes are moved onto the
    sheave contact points). 200 on the reference scenario: within 1.5 % of 400
    elements in rocker angle and filtered sheave forces (100: up to 5 %)."""
    tower_element_length: float = 0.0
    """Longest cable element within every tower's zone (mbs.tower_zone), m, measured in x as
    span / elements is. 0: the uniform mesh of mbs.elements elements (the default). > 0: a graded
    mesh (geometry.graded_mesh): a mesh point on every contact point, elements at most this long
    (within 0.1 %) over each zone, span / elements long away from the towers, neighbouring lengths
    within a factor 1.25; mbs.elements then sets the long elements, and the mesh has more."""
    tower_zone: float = 5.0
    """How far beyond each tower's outermost contact points the fine elements of
    mbs.tower_element_length reach, m (only with mbs.tower_element_length > 0)."""
    step: float = 1.0e-3
    """Time step, s; must divide simulation.output_step."""
    integrator: str = "generalized_alpha"
    """Integrator name, one of INTEGRATORS."""
    spectral_radius: float = 0.5
    """Spectral radius at infinity of generalized-alpha (numerical damping, 1 = none)."""
    newton_rtol: float = 1.0e-4
    """Relative Newton tolerance of the dynamic steps (against the start residual,
    about 4.4e5 N on the reference scenario: mostly the constraint forces, which
    Exudyn restarts from zero every step). 2e-4 (with contractivity 0.3: 19 %
    fewer iterations) moves the reference run's 20 Hz filtered sheave forces by up
    to 0.3 % of their peaks, but on the `line` 1e-4 itself already lies 0.6-1.9 %
    from 1e-8, past the 0.5 % solver check: not loosened (README). The carriage
    load needs 1e-6 (its built-in scenario sets it; README)."""
    jacobian_contractivity: float = 0.5
    """Modified Newton: a new Jacobian once an iteration (the third or later of a
    step) shrinks the residual by less than this factor (Exudyn's
    modifiedNewtonContractivity). 0.3 takes 14 % fewer iterations for 27 % more
    Jacobians on the reference run at tolerance 2e-4."""
    reuse_pattern: bool = True
    """The sparse LU of the dynamic steps reuses the analysed pattern of the
    Jacobian (Exudyn's reuseAnalyzedPattern): the same numbers, each
    factorisation about a quarter cheaper (false: the earlier behaviour)."""
    static_rtol: float = 1.0e-8
    """Relative Newton tolerance of the static solve."""
    static_load_steps: int = 1
    """Load steps of the static solve."""
    static_stabilizer: float = 1.0e4
    """Exudyn's stabilizerODE2term of the static solve: the mass matrix times this, scaled by
    1 - (load factor)^2, joins the Jacobian (never the residual) on the reduced load steps that
    follow a failed Newton solve, 1/s^2. The first solve at the full load is the plain Newton's,
    bit for bit; the rope sliding freely over frictionless rollers leaves that Jacobian nearly
    singular along the rope, and from some starts (the `line` with one cabin at 295-305 m) the
    plain Newton then fails at every load factor; 1e4 solves them (100 does not), each within 0.56 % of
    the exact polygon's forces like its neighbours. 0: off. Off on the earlier mesh (mbs.material_mesh =
    false), where it reached a wrong equilibrium (20 % of the deflection off the exact string) instead of
    failing."""
    contact_segments: int = 1
    """Straight contact segments per cable element (Exudyn allows at most 12).
    One suffices with sheave_hinges: the rope touches a sheave only at its
    hinge node; segments shorter than the contact overlap (~8 cm) would stiffen
    the contact. Without hinges use about 8."""
    rim_factor: float = 0.0
    """0: each sheave's penalty contact carries support.contact_stiffness and contact_damping (the
    default). >= 2: the lining as a spring: a light rim (RIM_MASS) on an isotropic
    spring-damper to the sheave's axle, in contact with the rope this many times stiffer, the spring
    set so that the two in series are the lining's stiffness when the two segments at the hinge touch
    (one touching: 1 / (1 + 1 / rim_factor) of it). Without rims the contact's own stiffness is the
    lining's, so the point compliance doubles when the rope's hinge drifts off its roller and one
    segment bears alone, and segments shorter than the contact's overlap (about 8 cm) stiffen it: a
    fine mesh at the rollers could not be used. The contacts are built at the lining's stiffness and the
    static solve stiffens them (stepwise only where Newton fails at once, static.rim_ramp). The line sets
    100 with 0.05 m elements at its towers (README, "The sheave rims")."""
    contact_range: float = 0.5
    """Cable elements whose midpoint is within this distance of a sheave's
    contact point get a contact, m; the two elements meeting at the contact
    point always do. With sheave_hinges the rope touches a sheave only at its
    hinge node: 0.5 (two elements at 200) gives the same results as 1.5 (six),
    and each contact costs about 2 % of a residual evaluation."""
    reduced_integration: bool = True
    """Reduced-order integration of the cable's axial strain (faster, locking-free)."""
    carriage_mass: float = 1.0e-3
    """Mass of the numerical carriage that slides on the rope, kg (tiny: no physics)."""
    pretension_rtol: float = 1.0e-5
    """Fixed right anchor: relative tolerance of the horizontal static tension."""
    sheave_hinges: bool = True
    """Rope node at each sheave contact point split in two with free slopes, so
    the rope can kink there as a string does (bending length sqrt(EI/S) is
    about 2 cm, far below an element)."""
    distributed_forces: str = "generic"
    """How the rope's self-weight and damping enter Exudyn: "generic" one
    ObjectGenericODE2 over all rope nodes (default), "per_element" a gravity
    load per element and a damper per node (the same equations; the earlier
    formulation, 1.45x the cost of a residual evaluation)."""
    material_mesh: bool = True
    """Mesh points and start shape where the rope's material rests in equilibrium
    (geometry.material_map): each sheave's hinge node lands on its contact point.
    false: at the chord's x (the earlier mesh; the rope then slides over the
    sheaves in the static solve, by about 1 cm on the reference scenario and by
    decimetres on a long inclined line, and the hinge ends up beside its sheave)."""
    settle_hinges: bool = True
    """Rebuild the mesh after the static solve with every sheave's hinge on the material where the
    rope's normal passes through the sheave's centre, and solve again from that state (static.settle:
    two more solves on the line), so each frictionless sheave pushes normal to the rope. false: one
    solve, the hinges where the start string put them (up to 42 mm beside their touching points on
    the line, whose rollers then push 12-21 % more horizontally than normal pushes would; the earlier
    numbers)."""
    kink_compliance: bool = True
    """The oscillator cabin's suspension in series with the point compliance the cubic cable
    elements miss under its carriage (mbs_ropeway.kink), the "mass" cabin hung from its carriage on
    that compliance alone: the cabin hangs from the exact string's kink, not from the element's
    smoothed centre line, which passes 0.47-0.75 mm above it on the reference mesh (0.5 m elements),
    varying with the carriage's place in its element; driven through the mesh that ripple rings a
    stiff suspension, or the mass, at v / dx. false: the earlier models (the numbers before)."""
    store_every_step: bool = False
    """Sensors store every time step instead of every simulation.output_step
    (the earlier behaviour; the outputs are the same)."""


def check(m: MbsSettings, scenario: Any) -> list[str]:
    """Every range problem of the [mbs] table, each naming its dotted key."""
    problems = [] if m.elements >= 2 else [f"mbs.elements: must be >= 2, got {m.elements}"]
    if not m.tower_element_length >= 0:
        problems.append(f"mbs.tower_element_length: must be >= 0 (0: a uniform mesh), got {m.tower_element_length}")
    if not m.tower_zone >= 0:
        problems.append(f"mbs.tower_zone: must be >= 0, got {m.tower_zone}")
    problems += positive("mbs.step", m.step)
    problems += one_of("mbs.integrator", m.integrator, INTEGRATORS)
    if not 0 <= m.spectral_radius <= 1:
        problems.append(f"mbs.spectral_radius: must be in [0, 1], got {m.spectral_radius}")
    problems += positive("mbs.newton_rtol", m.newton_rtol)
    if not 0 < m.jacobian_contractivity < 1:
        problems.append(f"mbs.jacobian_contractivity: must be in (0, 1), got {m.jacobian_contractivity}")
    problems += positive("mbs.static_rtol", m.static_rtol)
    if not m.static_stabilizer >= 0:
        problems.append(f"mbs.static_stabilizer: must be >= 0 (0: off), got {m.static_stabilizer}")
    if m.static_load_steps < 1:
        problems.append(f"mbs.static_load_steps: must be >= 1, got {m.static_load_steps}")
    if not 1 <= m.contact_segments <= 12:
        problems.append(f"mbs.contact_segments: must be in 1..12, got {m.contact_segments}")
    if not (m.rim_factor == 0 or m.rim_factor >= 2):
        problems.append(f"mbs.rim_factor: must be 0 (no rim) or at least 2, got {m.rim_factor}")
    elif m.rim_factor > 0:
        problems += _rim_check(scenario)
    problems += positive("mbs.contact_range", m.contact_range)
    problems += positive("mbs.carriage_mass", m.carriage_mass)
    problems += positive("mbs.pretension_rtol", m.pretension_rtol)
    problems += one_of("mbs.distributed_forces", m.distributed_forces, DISTRIBUTED_FORCES)
    return problems


def _rim_check(scenario: Any) -> list[str]:
    """A rim's mass is part of its sheave's (RIM_MASS, 1 kg; fixed sheaves carry none)."""
    problems = []
    for i, support in enumerate(scenario.towers):
        if support.type not in RIMS_MASSLESS and support.sheave_mass < RIM_MASS:
            problems.append(
                f"{scenario.tower_key(i)}.sheave_mass: mbs.rim_factor > 0 takes each rim's {RIM_MASS:g} kg from its "
                f"sheave's, got {support.sheave_mass}"
            )
    return problems


def run_check(m: MbsSettings, scenario: Any) -> list[str]:
    """Rules that matter only when this formulation runs (it samples on its own steps)."""
    sim = scenario.simulation
    if "carriage" in scenario.cabin_loads:
        problems = _carriage_run_check(scenario)
        if problems:
            return problems
    ratio = sim.output_step / m.step
    if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6 * ratio:
        return [f"mbs.step: {m.step} s must divide simulation.output_step = {sim.output_step} s"]
    return []


#: Nearest the carriage's drive point may come to the right anchor, m: the
#: vehicle stays on the rope (no leaving the rope is modelled for it) and its
#: trolley trails or leads the drive point by up to about speed / sqrt(cs / mass).
CARRIAGE_END_MARGIN = 2.0


def _carriage_run_check(scenario: Any) -> list[str]:
    """The carriage must stay on the rope for the whole run."""
    cabin, sim = scenario.cabin, scenario.simulation
    if cabin.position - 0.5 * scenario.cabin.trolley_wheelbase <= 0.0:
        return [f"cabin.position: the trolley's rear wheel would start off the rope at {cabin.position} m"]
    lag = 0.5 * cabin.ramp_time if cabin.drive == "ramp" else 0.0
    end = cabin.position + scenario.horizontal_speed * max(0.0, sim.duration - lag)
    if end > scenario.rope.span - CARRIAGE_END_MARGIN:
        return [
            f"simulation.duration: the carriage's drive point would reach x = {end:.2f} m, past "
            f"{CARRIAGE_END_MARGIN} m before the right anchor; the multibody carriage does not leave the rope"
        ]
    return []


#: Exudyn's own memory per cable element (objects, nodes, markers, sparse
#: Jacobian rows), bytes: a generous bound, measured well below it.
ELEMENT_BYTES = 20_000.0
#: float64 values stored per rope node and output time: Exudyn's sensor rows
#: (t and 4 coordinates), their stacked copy and the element ends derived from it.
NODE_VALUES = 16.0


def estimate(m: MbsSettings, scenario: Any, kind: str) -> list[Estimate]:
    """Memory, time steps and output samples of a run (see ropeway_spec.limits)."""
    from mbs_ropeway import geometry  # numpy only (a graded mesh is counted by making it)

    nodes = geometry.element_count(scenario) + 1 + 2 * scenario.sheave_count  # a hinge splits the node at each sheave
    memory = ELEMENT_BYTES * nodes
    keys = "mbs.elements" + (", mbs.tower_element_length, mbs.tower_zone" if m.tower_element_length > 0 else "")
    if kind == "static":
        return [Estimate("memory", memory, keys)]
    sim, out = scenario.simulation, scenario.output
    nt = samples(sim.duration, sim.output_step)
    memory += FLOAT * nt * (NODE_VALUES * nodes + COPIES * (out.map_points + len(out.probes) + 16))
    return [
        Estimate("memory", memory, f"{keys}, simulation.duration/output_step, output.map_points"),
        Estimate("steps", sim.duration / m.step, "simulation.duration/mbs.step"),
        Estimate("samples", nt, "simulation.duration/output_step"),
    ]
