"""The central claim on the reference statics: the two formulations agree, and both hold the rocker where the
exact string puts it.

Cabin positions are section 1's sweep (validation.sections.static.SWEEP) and the scenario's own; the checks
are the report's own (validation.metrics.static_checks at tolerances.STATIC_REL and FORCE_REL, the rocker's
moment balance at MOMENT_REL), so a failure here is a failure of ``ropeway validate``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from ropeway_spec.scenario import load_scenario
from validation import exact, metrics, tolerances
from validation.api import run_static
from validation.sections.static import SWEEP

REFERENCE = load_scenario("reference")
POSITIONS = [REFERENCE.cabin.position] + [round(f * REFERENCE.rope.span, 6) for f in SWEEP]


@pytest.fixture(scope="module")
def statics():
    """Both models' static solutions at every position (about 1 s per multibody solve)."""
    out = {}
    for p in POSITIONS:
        s = REFERENCE.with_values(**{"cabin.position": p})
        out[p] = (s, run_static("galerkin", s), run_static("mbs", s))
    return out


def test_the_formulations_agree_on_the_reference_statics_at_every_cabin_position(statics):
    # Measured on the reference: deflection lines within 0.7 % of the larger |w| (sag at 90 m), sheave
    # forces within 0.1 % of each sheave's own load, rocker angles within 0.3 % of the sweep's largest angle.
    scale = max(abs(r.rocker_angle) for _, a, b in statics.values() for r in (a, b))
    failed = []
    for p, (s, a, b) in statics.items():
        label = f"cabin at {p:g} m"
        checks = metrics.static_checks("static", label, a, b, rocker_scale=scale, with_rocker=True)
        checks += [metrics.rocker_moment_check("static", label, s, r) for r in (a, b)]
        assert len(checks) == 3 + 2 + 2
        failed += [(c.name, f"{c.difference:.2e} > {c.tolerance:g}") for c in checks if not c.passed]
    assert not failed, failed


def _rotated_tops(s, angle):
    """Sheave tops of the rocker turned by ``angle`` about its pivot (rocker frame: (-+a, axle + radius))."""
    sup = s.support
    height = sup.axle_height + sup.sheave_radius
    c, sn = math.cos(angle), math.sin(angle)
    return np.array(
        [
            [sup.pivot[0] + dx * c - height * sn, sup.pivot[1] + dx * sn + height * c]
            for dx in (-sup.half_spacing, sup.half_spacing)
        ]
    )


def exact_rocker_angle(s) -> tuple[float, np.ndarray]:
    """The rocker's static angle on the exact constant-tension string, and its sheave forces.

    For each trial angle the string is solved exactly with the sheaves as springs of the contact stiffness
    at their rotated tops and the cabin as a point weight; the angle is the root of the moment about the
    pivot (validation.exact.rocker_moment). Neither model is called.
    """
    r, sup, g = s.rope, s.support, s.simulation.gravity

    def solve(angle):
        tops = _rotated_tops(s, angle)
        _, forces = exact.string_static(
            tops[:, 0],
            r.span,
            r.tension,
            r.mass_per_length,
            g,
            [(x, y, sup.contact_stiffness) for x, y in tops],
            [(s.cabin.position, s.cabin.mass * g)],
        )
        return tops, forces

    def moment(angle):
        tops, forces = solve(angle)
        return exact.rocker_moment(
            forces, tops, sup.pivot, angle, sup.axle_height, sup.body_mass + 2 * sup.sheave_mass, g
        )

    angle = brentq(moment, -0.1, 0.1, xtol=1e-15)
    tops, forces = solve(angle)
    assert np.all(forces > 0)  # both sheaves carry the rope: the spring solution is the unilateral one
    return angle, forces


def test_both_rocker_angles_are_the_root_of_the_exact_string_moment(statics):
    # Tolerance: section 1's, STATIC_REL of the largest angle over the sweep (9.5 mrad). Measured: galerkin
    # within 1.6e-4 of its own angle at every position (point contact at the rotated tops, as here; the rest
    # is EI = 100 N m^2), mbs within 1.2 % of its own angle at 10 m and 1.6e-3 of the range (circle contact).
    angles = {p: exact_rocker_angle(s) for p, (s, _, _) in statics.items()}
    scale = max(abs(a) for a, _ in angles.values())
    assert scale > 5e-3  # the sweep turns the rocker both ways by several mrad
    for p, (_, a, b) in statics.items():
        angle, forces = angles[p]
        for r in (a, b):
            assert abs(r.rocker_angle - angle) <= tolerances.STATIC_REL * scale, (p, r.model, r.rocker_angle, angle)
            for fm, fe in zip(r.sheave_forces, forces):
                assert abs(fm - fe) <= tolerances.FORCE_REL * fe, (p, r.model, fm, fe)
        assert np.sign(a.rocker_angle) == np.sign(angle) == np.sign(b.rocker_angle) or abs(angle) < 1e-3
