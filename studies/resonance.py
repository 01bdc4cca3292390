"""Natural frequencies of the linearised system and the speeds at which a passage time matches a period.

The frequencies are the eigenvalues of the Galerkin model's Jacobian at its
static equilibrium without the cabin (rope modes, contacts at their static
forces, the rocker linearised about its static angle): f = |Im lambda| / 2 pi
of the oscillatory pairs. The rocker's frequency is the mode with the largest
share of rocker motion (angle times the half spacing against the modal
amplitudes). A passage of length d (the sheave spacing 2a, the span segments
left of, between and right of the sheaves) at speed v lasts d / v; it matches
the period 1/f at v = d f.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ropeway_spec.scenario import Scenario


@dataclass(frozen=True)
class Resonance:
    """A speed (m/s) at which passing ``length`` m takes one period of ``mode``."""

    speed: float
    frequency: float
    """Hz."""
    mode: str
    """"rocker" or "rope n" (n-th rope-dominated frequency)."""
    passage: str
    """What is passed: "sheave spacing", "left segment", ..."""
    length: float


def frequencies(scenario: Scenario, modes: int = 48) -> tuple[np.ndarray, float | None]:
    """Rope-dominated frequencies (Hz, ascending) and the rocker's (Hz, None without a rocker)."""
    from galerkin import static as static_solver
    from galerkin.system import build

    bare = scenario.with_values(**{"cabin.load": "none", "galerkin.modes": modes, "galerkin.solver": "Radau"})
    system = build(bare)
    state = static_solver.solve(system)
    y0 = np.concatenate([state.T, state.z, np.zeros(system.n + system.nz)])
    jac = system.jacobian(on_rope=False)(0.0, y0)
    values, vectors = np.linalg.eig(jac)
    keep = values.imag > 1e-6
    values, vectors = values[keep], vectors[:, keep]
    f = values.imag / (2 * np.pi)
    order = np.argsort(f)
    f, vectors = f[order], vectors[:, order]
    rocker = None
    if scenario.support.type == "rocker":
        n = system.n
        share = np.abs(vectors[n]) * scenario.support.half_spacing
        share = share / np.maximum(share + np.linalg.norm(vectors[:n], axis=0), 1e-300)
        k = int(np.argmax(share))
        rocker = float(f[k])
        f = np.delete(f, k)
    return f, rocker


def passages(scenario: Scenario) -> list[tuple[str, float]]:
    """(name, length m) of the passages whose times the cabin's speed sets."""
    sup, span = scenario.support, scenario.rope.span
    if sup.type == "rocker":
        assert sup.pivot is not None and sup.half_spacing is not None, "a rocker has a pivot and a half spacing"
        x1, x2 = sup.pivot[0] - sup.half_spacing, sup.pivot[0] + sup.half_spacing
    elif sup.type in ("fixed", "sprung"):
        x1, x2 = sup.sheave_x[0], sup.sheave_x[-1]
    else:
        return [("span", span)]
    found = [("sheave spacing", x2 - x1), ("left segment", x1), ("right segment", span - x2), ("span", span)]
    return [(name, length) for name, length in found if length > 0]


def resonances(scenario: Scenario, low: float, high: float, rope_modes: int = 6) -> list[Resonance]:
    """Every resonance speed in [low, high] m/s from the lowest rope frequencies and the rocker's."""
    rope, rocker = frequencies(scenario)
    modes = [(f"rope {i + 1}", float(f)) for i, f in enumerate(rope[:rope_modes])]
    if rocker is not None:
        modes.insert(0, ("rocker", rocker))
    found = [
        Resonance(length * f, f, mode, name, length)
        for mode, f in modes
        for name, length in passages(scenario)
        if low <= length * f <= high
    ]
    return sorted(found, key=lambda r: r.speed)
