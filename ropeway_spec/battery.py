"""The roller battery: a balanced tree of beams given level by level (``[[support.level]]``).

The top beam pivots on ``support.pivot``; each level's beams pivot at the ends
of the level above; the last level's ends carry the rollers (sheave axles), so
n levels give 2^n - 1 beams and 2^n rollers. In a beam's frame (origin at its
pivot, x along the beam at zero angle) its ends are (-a, d) and (+a, d), its
centre of mass is (0, d), and a roller's contact point is its top,
(+-a, d + R) in the frame of the beam that carries it.

Numbering, shared by every formulation and the outputs: beams level by level,
left to right (heap order: beam j's children are 2j + 1 and 2j + 2, 0-based);
rollers left to right (leaf beam j carries rollers 2 (j - first leaf) and the
next). Beam angles are absolute (from the horizontal, counter-clockwise
positive), one degree of freedom each. A one-level battery is the rocker of
``support.type = "rocker"``.

Pure data and the checks of the input; no physics of either model.
"""

from __future__ import annotations

from dataclasses import dataclass

from ropeway_spec.tomlio import non_negative, positive

#: Most levels of a battery (2^5 = 32 rollers; real towers carry 4 to 16).
MAX_LEVELS = 5


@dataclass(frozen=True)
class Level:
    """One level of beams of a roller battery (every beam of the level alike)."""

    half_spacing: float | None = None
    """Pivot to each end of a beam, a, m."""
    axle_height: float | None = None
    """Height d of the ends and the centre of mass above the pivot, in the beam's frame, m."""
    mass: float | None = None
    """Mass of each beam (rollers not included), kg."""
    inertia: float | None = None
    """Inertia of each beam about its centre of mass, kg m^2."""
    pivot_damping: float = 0.0
    """Rotational viscous damper at each pivot of this level, N m s/rad: the moment
    -c (rate of the beam's angle minus its parent's; the top beam's own rate)."""


def beam_count(levels: int) -> int:
    """Number of beams of an n-level battery, 2^n - 1."""
    return 2**levels - 1


def beam_level(beam: int) -> int:
    """Level (0 = top) of beam ``beam`` (0-based, heap order)."""
    return (beam + 1).bit_length() - 1


def roller_offsets(levels: tuple[Level, ...]) -> list[float]:
    """x of each roller relative to the pivot with every beam level, m, left to right."""
    offsets = [0.0]
    for level in levels:
        a = level.half_spacing or 0.0
        offsets = [x + side * a for x in offsets for side in (-1.0, 1.0)]
    return offsets


def check_levels(
    levels: tuple[Level, ...], pivot_x: float, radius: float, span: float, key: str = "support"
) -> list[str]:
    """Every problem of the levels of a battery, each naming its key (``key``: the tower's, e.g. ``support[1]``)."""
    if not levels:
        return [f"{key}.level: a battery needs at least one level ([[support.level]] with half_spacing, ...)"]
    if len(levels) > MAX_LEVELS:
        return [f"{key}.level: at most {MAX_LEVELS} levels ({2**MAX_LEVELS} rollers), got {len(levels)}"]
    problems: list[str] = []
    for i, level in enumerate(levels):
        problems += _check_level(f"{key}.level[{i}]", level)
    if problems:
        return problems
    return _check_rollers(levels, pivot_x, radius, span, key)


def _check_level(key: str, level: Level) -> list[str]:
    missing = [name for name in ("half_spacing", "axle_height", "mass", "inertia") if getattr(level, name) is None]
    if missing:
        return [f"{key}.{name}: required for a battery level" for name in missing]
    return [
        *positive(f"{key}.half_spacing", level.half_spacing),
        *positive(f"{key}.mass", level.mass),
        *positive(f"{key}.inertia", level.inertia),
        *non_negative(f"{key}.pivot_damping", level.pivot_damping),
    ]


def _check_rollers(levels: tuple[Level, ...], pivot_x: float, radius: float, span: float, key: str) -> list[str]:
    """Neighbouring rollers at least two radii apart (beams level), every roller inside the span."""
    problems = []
    xs = [pivot_x + x for x in roller_offsets(levels)]
    for i in range(len(xs) - 1):
        gap = xs[i + 1] - xs[i]
        if gap < 2 * radius:
            level = len(levels) - 1 - _trailing_ones(i)  # the level whose beam ends part rollers i and i + 1
            problems.append(
                f"{key}.level[{level}].half_spacing: rollers {i + 1} and {i + 2} overlap or cross "
                f"(centres {gap:.4g} m apart with the beams level, less than two sheave radii, {2 * radius:.4g} m)"
            )
    for i, x in enumerate(xs):
        if not 0 < x < span:
            problems.append(f"{key}.pivot: roller {i + 1} at x = {x:.4g} m is outside the span (0, {span})")
    return problems


def _trailing_ones(i: int) -> int:
    return (i ^ (i + 1)).bit_length() - 1


def total_mass(levels: tuple[Level, ...], sheave_mass: float) -> float:
    """Mass of the whole battery, beams and rollers, kg."""
    return sum((lv.mass or 0.0) * 2**i for i, lv in enumerate(levels)) + sheave_mass * 2 ** len(levels)
