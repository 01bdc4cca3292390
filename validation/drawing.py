"""A drawing of the scenario: the rope at rest, the tower with its beams and rollers, the cabin at its start.

The whole span is drawn with the vertical scale exaggerated (the sag of a taut
rope is a fraction of a percent of the span); below it the tower to true scale.
The geometry is drawn from the scenario and one formulation's static result
(beam angles, deflection line), with the kinematics of the roller tree written
here: each beam's ends lie at its pivot plus the beam's rotation of
(+-half_spacing, axle_height), children pivot at their parent's ends, and the
last level's ends are the roller axles (ropeway_spec.battery).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle

from ropeway_spec.results import StaticResult
from ropeway_spec.scenario import Scenario

#: Metres drawn beside the outer rollers in the true-scale view of the tower.
TOWER_MARGIN_M = 2.5


@dataclass
class TowerShape:
    """What is drawn of a tower, m: beams as (left end, right end, pivot), roller centres."""

    beams: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = field(default_factory=list)
    rollers: list[np.ndarray] = field(default_factory=list)
    radius: float = 0.0
    """The rollers' radius, m (one tower's)."""


def tower_shape(scenario: Scenario, static: StaticResult) -> TowerShape:
    """The beams and rollers of every tower at the static beam angles (rollers left to right over all towers)."""
    shape = TowerShape()
    for part in tower_shapes(scenario, static):
        shape.beams += part.beams
        shape.rollers += part.rollers
    return shape


def tower_shapes(scenario: Scenario, static: StaticResult) -> list[TowerShape]:
    """The shape of each tower with sheaves, left to right."""
    tops = np.asarray(static.sheave_points, dtype=float).reshape(-1, 2)
    angles = np.atleast_1d(static.beam_angles if np.size(static.beam_angles) else static.rocker_angle)
    shapes, sheave, beam = [], 0, 0
    for sup in scenario.towers:
        if sup.type != "none":
            shapes.append(_one_tower(sup, tops[sheave : sheave + sup.sheave_count], angles[beam:]))
        sheave, beam = sheave + sup.sheave_count, beam + sup.beam_count
    return shapes


def _one_tower(sup, tops: np.ndarray, angles: np.ndarray) -> TowerShape:
    """One tower's beams and rollers: ``tops`` its contact points, ``angles`` its beam angles first."""
    shape = TowerShape(radius=sup.sheave_radius)
    if sup.type in ("fixed", "sprung"):
        shape.rollers = [np.array([x, y - sup.sheave_radius]) for x, y in tops]
    elif sup.turns:
        assert sup.pivot is not None, "a rocker or battery has a pivot"
        given = (
            [(sup.half_spacing, sup.axle_height)]
            if sup.type == "rocker"
            else [(lv.half_spacing, lv.axle_height) for lv in sup.level]
        )
        levels = [(float(a or 0.0), float(d or 0.0)) for a, d in given]  # checked present at load
        pivots = [np.asarray(sup.pivot, dtype=float)]
        beam = 0
        for a, d in levels:
            ends = []
            for pivot in pivots:
                left, right = (pivot + _turned(angles[beam], side * a, d) for side in (-1.0, 1.0))
                shape.beams.append((left, right, pivot))
                ends += [left, right]
                beam += 1
            pivots = ends
        shape.rollers = pivots
    return shape


def _turned(angle: float, x: float, y: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([c * x - s * y, s * x + c * y])


def draw(scenario: Scenario, static: StaticResult) -> Figure:
    """The drawing: the whole span (vertical scale exaggerated) and each tower to scale below it."""
    shape, towers = tower_shape(scenario, static), tower_shapes(scenario, static)
    fig = Figure(figsize=(8.0, 4.4 if shape.rollers else 2.8), layout="constrained")
    if not shape.rollers:
        _draw_span(fig.subplots(1, 1), scenario, static, shape)
        return fig
    grid = fig.add_gridspec(2, len(towers), height_ratios=[2.0, 1.0])
    _draw_span(fig.add_subplot(grid[0, :]), scenario, static, shape)
    first = 0
    for i, part in enumerate(towers):
        label = "the tower" if len(towers) == 1 else f"tower {i + 1}"
        _draw_tower(fig.add_subplot(grid[1, i]), static, part, first, label)
        first += len(part.rollers)
    return fig


def _draw_span(ax, scenario: Scenario, static: StaticResult, shape: TowerShape) -> None:
    x, w = np.asarray(static.x), np.asarray(static.w)
    ax.plot(x, w, color="0.15", lw=1.2, label="rope at rest")
    ax.plot([x[0], x[-1]], [w[0], w[-1]], "^", color="0.3", ms=9)
    for left, right, pivot in shape.beams:
        ax.plot([left[0], pivot[0], right[0]], [left[1], pivot[1], right[1]], color="tab:green", lw=1.5)
    radii = [t.sheave_radius for t in scenario.towers for _ in range(t.sheave_count)]
    for centre, radius in zip(shape.rollers, radii):  # the axle and the roller's top, where the rope rests
        ax.plot([centre[0]] * 2, [centre[1], centre[1] + radius], color="tab:green", lw=1.5)
        ax.plot(centre[0], centre[1] + radius, "o", color="tab:green", ms=4)
    _draw_cabin(ax, scenario, static)
    ax.set_title(f"{scenario.name}: the rope at rest (vertical scale exaggerated)", fontsize=9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")


def _draw_cabin(ax, scenario: Scenario, static: StaticResult) -> None:
    places = static.cabins_x if len(static.cabins_x) else [static.cabin_x]
    for k, (cabin, x) in enumerate(zip(scenario.cabins, places)):
        if cabin.load != "none" and np.isfinite(x):
            tag = "" if len(scenario.cabins) == 1 else f" {k + 1}"
            _draw_one(ax, scenario, static, cabin, float(x), tag)


def _draw_one(ax, scenario: Scenario, static: StaticResult, cabin, x: float, tag: str) -> None:
    """One cabin at its start ``x`` (m), its speed as an arrow."""
    y = float(np.interp(x, static.x, static.w))
    ax.plot(x, y, "v", color="tab:red", ms=9, label=f"cabin{tag} ({cabin.load}, {cabin.mass:g} kg) at start")
    if cabin.speed > 0:
        start, end = (x + f * scenario.rope.span for f in (0.01, 0.08))
        ax.annotate("", xy=(end, y), xytext=(start, y), arrowprops={"arrowstyle": "->", "color": "tab:red"})
        ax.text(start, y, f" {cabin.speed:g} m/s", fontsize=7, color="tab:red", va="bottom")


def _draw_tower(ax, static: StaticResult, shape: TowerShape, first: int = 0, label: str = "the tower") -> None:
    """One tower to scale, its rollers numbered from ``first`` + 1 (left to right over all towers)."""
    radius = shape.radius
    xs = [c[0] for c in shape.rollers]
    left, right = min(xs) - TOWER_MARGIN_M, max(xs) + TOWER_MARGIN_M
    keep = (static.x >= left) & (static.x <= right)
    ax.plot(static.x[keep], static.w[keep], color="0.15", lw=1.2)
    for end_a, end_b, pivot in shape.beams:
        ax.plot([end_a[0], end_b[0]], [end_a[1], end_b[1]], color="tab:green", lw=3, solid_capstyle="round")
        ax.plot([pivot[0], pivot[0]], [pivot[1], (end_a[1] + end_b[1]) / 2], color="tab:green", lw=1.5)
        ax.plot(*pivot, "^", color="tab:green", ms=8)
    for i, centre in enumerate(shape.rollers):
        ax.add_patch(Circle(tuple(centre), radius, fill=False, color="tab:green", lw=1.2))
        ax.annotate(str(first + i + 1), tuple(centre), ha="center", va="center", fontsize=7)
    ax.set_xlim(left, right)
    ax.set_aspect("equal", adjustable="box")
    what = "beams at their static angles, rollers" if shape.beams else "sheaves"
    ax.set_title(f"{label} to scale: {what} numbered left to right", fontsize=9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
