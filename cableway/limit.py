"""The carriage's limiting case: on a rigid straight rope, the cable way.

A carriage (cabin.load = "carriage") on a rope made rigid (a very high
tension, negligible mass, no damping) and straight (no tower), between anchors
at different heights so that its chord is inclined at alpha, is the second
source's cable-way cabin (cableway.ode) with the same masses, stiffnesses,
dampings, alpha and w0 R = cabin.speed (along the rope). This module builds
the pair of inputs and measures the differences; the tests and the report's
carriage section use it.
"""

from __future__ import annotations

import math

import numpy as np

from cableway.params import Cableway
from cableway.result import CablewayResult
from ropeway_spec.results import DynamicResult
from ropeway_spec.scenario import Scenario, load_scenario

#: The cable way's own inclination, deg (its default, the second source's value).
ALPHA = 35.0
#: The cable way's drum speed w0 R (180 deg/s on a 1 m roll), m/s: the carriage's cabin.speed.
SPEED = math.pi
#: Horizontal span of the rigid rope, m: the drive point travels 25 m along it in 8 s.
SPAN = 40.0
#: The rope made rigid: its deflection under the vehicle is ~1e-6 m, its lowest
#: mode ~1e4 Hz; the Galerkin side then needs a few modes only (the
#: residual-flexibility tail carries the static compliance) and an implicit method.
RIGID = {
    "rope.span": SPAN,
    "rope.tension": 1.0e10,
    "rope.mass_per_length": 0.01,
    "rope.axial_stiffness": 1.0e13,
    "rope.damping": 0.0,
    "rope.right_anchor": "fixed",
    "support.type": "none",
    "cabin.position": 5.0,
    "cabin.drive": "step",
    "output.probes": [SPAN / 2],
    "galerkin.modes": 4,
    "galerkin.solver": "Radau",
    "galerkin.rtol": 1.0e-7,
    # the rope's deflection is ~1e-6 m here: an atol below it makes the step
    # resolve the stiff modes' ringing (30 s of CPU per simulated second)
    "galerkin.atol": 1.0e-6,
    "mbs.elements": 40,
    "mbs.newton_rtol": 1.0e-10,
}
#: Agreement asked of each signal, relative to the cable way's peak of it (the issue's 0.5 %).
TOLERANCE = 5.0e-3
#: The compared signals: name -> unit.
SIGNALS = {
    "trolley travel along the rope": "m",
    "bearing deflection": "m",
    "swing angle": "rad",
    "excursion": "m",
    "towing force": "N",
}


def rigid_scenario(base: Scenario | None = None, alpha: float = ALPHA, duration: float = 8.0) -> Scenario:
    """The carriage of ``base`` (default: the built-in ``carriage``) on the rigid rope inclined at ``alpha`` (deg)."""
    base = base or load_scenario("carriage")
    values = RIGID | {
        "rope.right_height": SPAN * math.tan(math.radians(alpha)),
        "cabin.speed": SPEED,
        "simulation.duration": duration,
        "simulation.output_step": 0.01,
    }
    return base.with_values(**values)


def cableway_of(scenario: Scenario) -> Cableway:
    """The cable way with the carriage's parameters: alpha of the chord, w0 R = cabin.speed (R = 1 m)."""
    c, sim = scenario.cabin, scenario.simulation
    return Cableway(
        m1=c.trolley_mass,
        m2=c.bearing_mass,
        m3=c.mass,
        I3=c.cabin_inertia,
        g=sim.gravity,
        alpha=math.degrees(math.atan(scenario.rope.chord_slope)),
        w0=math.degrees(c.speed),
        R=1.0,
        cf=c.bearing_stiffness,
        cs=c.towing_stiffness,
        d=c.bearing_damping,
        Dbeta=c.swing_damping,
        l=c.hanger_length,
        r=c.bearing_offset,
        duration=sim.duration,
        output_step=sim.output_step,
        rtol=1.0e-10,
        atol=1.0e-12,
    )


def signal_pairs(
    scenario: Scenario, result: DynamicResult, reference: CablewayResult
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """(carriage, cable way) per compared signal on the common output grid."""
    if result.t.shape != reference.t.shape or not np.allclose(result.t, reference.t, atol=1e-9):
        raise ValueError("the carriage run and the cable way are on different output grids")
    stretch, cs = scenario.rope.chord_factor, scenario.cabin.towing_stiffness
    gap = reference.excursion + cableway_of(scenario).s0  # trolley minus the drum's rope end, along the rope
    extra = result.extra
    return {
        "trolley travel along the rope": ((result.cabin_x - result.cabin_x[0]) * stretch, reference.s - reference.s[0]),
        "bearing deflection": (extra["cabin_bearing_deflection"], reference.u),
        "swing angle": (extra["cabin_swing_angle"], np.radians(reference.beta_deg)),
        "excursion": (extra["cabin_excursion"], gap),
        "towing force": (extra["towing_force"], -cs * gap),
    }


def peak_errors(pairs: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict[str, float]:
    """max |carriage - cable way| / max |cable way| per signal, 1."""
    return {name: float(np.max(np.abs(a - b)) / np.max(np.abs(b))) for name, (a, b) in pairs.items()}
