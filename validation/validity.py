"""Whether a result stays inside the assumptions both models make.

Read from a result and its scenario after the static solve and after each
run; the models themselves never check this. Both formulations describe a
taut rope with small slopes under a horizontal tension S: the Galerkin model
is a linear string (constant tension, vertical deflection only), the
multibody rope is geometrically exact but its sheaves, contact and cabin
sit on that same picture (vertical contact forces at the sheave tops, the
rocker's contact points rotated with it, a penalty contact much shallower
than a sheave). Each rule below states its quantity, a warning limit, a hard
limit past which the result is not an answer of these models (the run then
ends with exit 1), and the reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ropeway_spec.results import DynamicResult, StaticResult
from ropeway_spec.scenario import Scenario


@dataclass(frozen=True)
class Rule:
    """One assumption, with its limits."""

    quantity: str
    """What is measured (the start of the sentence)."""
    warn: float
    """Above this: a warning."""
    hard: float | None
    """Above this: the run has left the model (None: warning only)."""
    reason: str


RULES: dict[str, Rule] = {
    "slope": Rule(
        "largest rope slope |dw/dx| against the chord",
        0.15,
        0.5,
        "the string takes the tension along the rope as S; it is S sqrt(1 + slope^2): 1.1 % more at 0.15, "
        "12 % at 0.5, more than twice the 5 % agreement budget of the cross-check",
    ),
    "sag": Rule(
        "sag-to-span ratio",
        0.0375,
        0.125,
        "a parabola's anchor slope is 4 f/L: these are the slope limits 0.15 and 0.5 as a sag",
    ),
    "rocker": Rule(
        "beam angle against the line over its tower |phi - alpha| (rad)",
        0.1,
        0.5,
        "the contact forces act at the rotated sheave points, not where the rope meets the sheave: at 0.1 rad "
        "from the rope's line they are 0.1 R off the sheave tops and tilted 5.7 deg; alpha, the line's angle, "
        "is the mean of the chords' from the tower to its neighbours (0 on a level span with one tower); at 0.5 "
        "rad (29 deg) the sheave heights move by half the "
        "rocker spacing and the contact model has no meaning (real rockers have stops long before)",
    ),
    "penetration": Rule(
        "sheave penetration F/k against the sheave radius",
        0.1,
        1.0,
        "the penalty contact stands for a rigid sheave: a penetration of 0.1 R moves the contact point "
        "noticeably, one radius puts the rope through the sheave's axle",
    ),
    "speed": Rule(
        "cabin speed against the wave speed sqrt(S/mu)",
        0.5,
        None,
        "the moving-load response grows like 1/(1 - v^2/c^2) towards the wave speed c (4/3 of the "
        "static value at c/2) and the front steepens, so results are sensitive to the discretisation; "
        "speeds at or above c are refused as input",
    ),
    "force": Rule(
        "largest point force (cabin or sheave) against the tension S",
        0.3,
        1.0,
        "a point force F kinks the string by the slope change F/S: 0.3 is the 0.15 slope limit on "
        "each side, a force as large as the tension kinks it by 45 deg",
    ),
    "hanger": Rule(
        "carriage cabin's depth below the rope at a tower against the tower's clearance to the ground "
        "(support.ground_height)",
        1.0,
        None,
        "the cabin's centre of mass (r + u + l cos(beta) below the rope) would pass below the ground "
        "there; a warning only: the models have no ground",
    ),
}


@dataclass(frozen=True)
class Finding:
    """A result beyond a rule's limit."""

    model: str
    stage: str
    """"static" or "dynamic"."""
    rule: str
    """A key of RULES."""
    value: float
    limit: float
    hard: bool

    def sentence(self) -> str:
        """One sentence naming the quantity, its value and the limit."""
        r = RULES[self.rule]
        kind = "hard limit" if self.hard else "warning limit"
        return (
            f"{self.model} {self.stage}: {r.quantity} is {self.value:.4g}, above the {kind} "
            f"{self.limit:.4g} ({r.reason.split(';')[0].split(':')[0]})"
        )


def assess(scenario: Scenario, result: StaticResult | DynamicResult) -> list[Finding]:
    """Every rule a static or dynamic result exceeds (hard findings replace warnings of the same rule)."""
    stage = "dynamic" if isinstance(result, DynamicResult) else "static"
    found = []
    for rule, value in measures(scenario, result).items():
        r = RULES[rule]
        if not math.isfinite(value) or value <= r.warn:
            continue
        limit = r.hard if r.hard is not None and value > r.hard else None
        found.append(Finding(result.model, stage, rule, value, r.warn if limit is None else limit, limit is not None))
    return found


def measures(scenario: Scenario, result: StaticResult | DynamicResult) -> dict[str, float]:
    """The measured value of every rule that applies to the scenario (dimensionless, rad for the rocker)."""
    # the dynamic deflection is read on the map grid over all times, the static one on its own grid
    x, w = (result.map_x, result.map_w) if isinstance(result, DynamicResult) else (result.x, result.w)
    angle, sheave, cabin = result.rocker_angle, result.sheave_forces, result.cabin_force
    rope = scenario.rope
    x = np.asarray(x, float)
    w = np.asarray(w, float) - rope.chord_slope * x  # about the chord (w is absolute)
    values = {
        "slope": _largest_slope(x, w),
        "sag": max(0.0, -_nanmin(w)) / rope.span,
    }
    if scenario.beam_count >= 1:  # the largest beam angle from its tower's line
        beams = np.asarray(result.beam_angles, float)
        beams = beams if beams.size else np.asarray(angle, float)
        values["rocker"] = _nanmax(np.abs(beams - line_angles(scenario)))
    forces = np.asarray(sheave, float)
    if scenario.has_support and forces.size:
        values["penetration"] = _penetration(scenario, forces)
    if scenario.has_cabin:  # the fastest cabin
        values["speed"] = max(scenario.horizontal_speeds) / scenario.wave_speed
    if isinstance(result, DynamicResult) and result.cabin_count > 1:
        cabin = result.cabins[..., 3]  # every cabin's force
    elif isinstance(result, StaticResult) and len(result.cabins_force):
        cabin = result.cabins_force
    values["force"] = max(_nanmax(np.abs(forces)), _nanmax(np.abs(np.asarray(cabin, float)))) / rope.tension
    if scenario.cabins[0].load == "carriage" and any(t.ground_height is not None for t in scenario.towers):
        values["hanger"] = _hanger_reach(scenario, result)
    return values


def line_angles(scenario: Scenario) -> np.ndarray:
    """The angle alpha of the rope's line over the tower of every beam (``beam_angles`` order), rad: the
    mean of the chords' angles from the tower (its pivot, or its sheaves' mean point) to its neighbours
    (the towers beside it or the anchors)."""
    rope, towers = scenario.rope, scenario.towers
    points = [(0.0, 0.0), *(_tower_point(t) for t in towers), (rope.span, rope.right_height)]
    angles = []
    for k, tower in enumerate(towers, start=1):
        (x0, y0), (x1, y1), (x2, y2) = points[k - 1 : k + 2]
        alpha = 0.5 * (math.atan2(y1 - y0, x1 - x0) + math.atan2(y2 - y1, x2 - x1))
        angles += [alpha] * tower.beam_count
    return np.array(angles)


def _tower_point(tower) -> tuple[float, float]:
    """Where a tower holds the rope, for its line's angle: the pivot, or the sheaves' mean contact point, m."""
    if tower.pivot is not None:
        return float(tower.pivot[0]), float(tower.pivot[1])
    return float(np.mean(tower.sheave_x)), float(np.mean(tower.sheave_top))


def _hanger_reach(scenario: Scenario, result: StaticResult | DynamicResult) -> float:
    """Largest ratio over the towers with a ground of the cabin's depth below the rope at the tower to
    the rope's height above that ground there (static: the cabin hanging plumb at its rest deflection;
    dynamic: while the trolley is within the tower's reach, r + u(t) + l cos(beta(t)) below the rope at
    the tower, the trolley's own height change included)."""
    cab, g = scenario.cabin, scenario.simulation.gravity
    x, w = (result.map_x, result.map_w[0]) if isinstance(result, DynamicResult) else (result.x, result.w)
    worst = 0.0
    for tower in scenario.towers:
        if tower.ground_height is None or tower.type == "none":
            continue
        centre, half = _tower_extent(tower)
        top = float(np.interp(centre, np.asarray(x, float), np.asarray(w, float)))  # the rope at the tower
        if isinstance(result, DynamicResult):
            near = np.abs(np.asarray(result.cabin_x) - centre) <= half + cab.hanger_length + cab.bearing_offset
            if not near.any():
                continue
            extra = result.extra
            drop = top - np.asarray(result.cabin_y)[near]  # the trolley below the rope's height at the tower
            depth = float(
                np.max(
                    drop
                    + cab.bearing_offset
                    + np.asarray(extra["cabin_bearing_deflection"])[near]
                    + cab.hanger_length * np.cos(np.asarray(extra["cabin_swing_angle"])[near])
                )
            )
        else:
            depth = cab.bearing_offset + (cab.bearing_mass + cab.mass) * g / cab.bearing_stiffness + cab.hanger_length
        worst = max(worst, depth / (top - tower.ground_height))
    return worst


def _tower_extent(tower) -> tuple[float, float]:
    """x of a tower's centre and half its width over the sheaves, m."""
    if tower.type in ("fixed", "sprung"):
        xs = np.asarray(tower.sheave_x, float)
        return float(xs.mean()), float(np.ptp(xs)) / 2 + tower.sheave_radius
    reach = (tower.half_spacing or 0.0) if tower.type == "rocker" else sum(lv.half_spacing for lv in tower.level)
    return float(tower.pivot[0]), reach + tower.sheave_radius


def _penetration(scenario: Scenario, forces: np.ndarray) -> float:
    """Largest sheave penetration F / k over the sheave radius, over every tower (forces (..., sheaves))."""
    out, first = 0.0, 0
    for tower in scenario.towers:
        mine = forces[..., first : first + tower.sheave_count]
        first += tower.sheave_count
        if tower.type != "none" and mine.size:
            out = max(out, _nanmax(mine) / tower.contact_stiffness / tower.sheave_radius)
    return out


def _largest_slope(x: np.ndarray, w: np.ndarray) -> float:
    """max |dw/dx| between neighbouring grid points (w: (points,) or (times, points))."""
    dx = np.diff(x)
    keep = dx > 0
    if not keep.any():
        return math.nan
    slopes = np.diff(w, axis=-1)[..., keep] / dx[keep]
    return _nanmax(np.abs(slopes))


def _nanmax(values: np.ndarray) -> float:
    values = np.asarray(values, float)
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size else 0.0


def _nanmin(values: np.ndarray) -> float:
    values = np.asarray(values, float)
    finite = values[np.isfinite(values)]
    return float(finite.min()) if finite.size else 0.0


def warnings(findings: list[Finding]) -> list[str]:
    """The sentences of all findings (for summary.json, the console and the report)."""
    return [f.sentence() for f in findings]


def hard(findings: list[Finding]) -> list[Finding]:
    """The findings past a hard limit."""
    return [f for f in findings if f.hard]


class InvalidResult(Exception):
    """A result past a hard limit: the run ends with exit 1 and these sentences."""

    def __init__(self, findings: list[Finding]):
        self.findings = findings
        super().__init__("; ".join(f.sentence() for f in findings))


def raise_if_hard(findings: list[Finding]) -> None:
    """Raise InvalidResult when any finding is past its hard limit."""
    if hard(findings):
        raise InvalidResult(hard(findings))
