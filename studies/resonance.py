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

from ropeway_spec.battery import beam_level
from ropeway_spec.scenario import Scenario, Support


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


def frequencies(scenario: Scenario, modes: int = 48) -> tuple[np.ndarray, dict[str, float]]:
    """Rope-dominated frequencies (Hz, ascending) and each turning beam's (Hz, by name: "rocker" for the one
    rocker, else "beam j" in ``beam_angles`` order): the mode with the largest share of that beam's angle."""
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
    names = ["rocker"] if scenario.one_rocker else [f"beam {j + 1}" for j in range(scenario.beam_count)]
    beams: dict[str, float] = {}
    taken: list[int] = []
    rope_part = np.linalg.norm(vectors[: system.n], axis=0)
    for name, index, arm in zip(names, system.towers.beam_index(), _arms(scenario)):
        share = np.abs(vectors[system.n + index]) * arm
        share = share / np.maximum(share + rope_part, 1e-300)
        share[taken] = -1.0  # one mode per beam
        k = int(np.argmax(share))
        beams[name] = float(f[k])
        taken.append(k)
    return np.delete(f, taken), beams


def _arms(scenario: Scenario) -> list[float]:
    """Each turning beam's half spacing (m, ``beam_angles`` order): its angle times this is a length."""
    arms: list[float] = []
    for t in scenario.towers:
        if t.type == "rocker":
            assert t.half_spacing is not None, "a rocker has a half spacing"
            arms.append(t.half_spacing)
        elif t.type == "battery":
            arms += [float(t.level[beam_level(b)].half_spacing or 0.0) for b in range(t.beam_count)]
    return arms


def _extent(tower: Support) -> tuple[float, float] | None:
    """x of a tower's first and last sheave, m (beams level: Support.roller_x), None without sheaves."""
    xs = tower.roller_x()
    return (xs[0], xs[-1]) if xs else None


def passages(scenario: Scenario) -> list[tuple[str, float]]:
    """(name, length m) of the passages whose times the cabin's speed sets: each tower's sheaves, the
    segments between the towers and the anchors, the span. One tower: "sheave spacing", "left segment",
    "right segment"; several: "tower i sheaves", "segment j" (left to right)."""
    span = scenario.rope.span
    extents = [e for e in (_extent(t) for t in scenario.towers) if e is not None]
    if not extents:
        return [("span", span)]
    ends = [0.0, *(x for e in extents for x in e), span]
    segments = [ends[2 * j + 1] - ends[2 * j] for j in range(len(extents) + 1)]
    if len(extents) == 1:
        (x1, x2), (left, right) = extents[0], segments
        found = [("sheave spacing", x2 - x1), ("left segment", left), ("right segment", right), ("span", span)]
    else:
        found = [(f"tower {i + 1} sheaves", x2 - x1) for i, (x1, x2) in enumerate(extents)]
        found += [(f"segment {j + 1}", d) for j, d in enumerate(segments)] + [("span", span)]
    return [(name, length) for name, length in found if length > 0]


def resonances(scenario: Scenario, low: float, high: float, rope_modes: int = 6) -> list[Resonance]:
    """Every resonance speed in [low, high] m/s from the lowest rope frequencies and the rocker's."""
    rope, beams = frequencies(scenario)
    modes = [*beams.items(), *((f"rope {i + 1}", float(f)) for i, f in enumerate(rope[:rope_modes]))]
    found = [
        Resonance(length * f, f, mode, name, length)
        for mode, f in modes
        for name, length in passages(scenario)
        if low <= length * f <= high
    ]
    return sorted(found, key=lambda r: r.speed)
