"""Scenario geometry the multibody model needs: sheaves, mesh, start shape.

Pure functions of the scenario (no Exudyn): the unloaded sheave centres and
contact points, the node positions of the cable mesh and the start shape of
the rope above every sheave.
"""

from __future__ import annotations

import math

import numpy as np

from mbs_ropeway import battery
from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import Scenario, Support

#: Start penetration of the rope into each sheave, m: a few millimetres of
#: real overlap make the contact active from the first Newton step, so the
#: static solve cannot slip through to a wrong equilibrium below the sheave.
START_PENETRATION = 2.0e-3


def sheave_centres(support: Support, angle: float = 0.0, lift: np.ndarray | None = None) -> np.ndarray:
    """Sheave centres [x, y], m, shape (sheaves, 2).

    ``angle`` rotates a rocker about its pivot (CCW +); ``lift`` adds the
    vertical displacement of sprung sheaves.
    """
    r = support.sheave_radius
    if support.type == "battery":  # every beam at ``angle``
        return battery.centres(support, np.full(support.beam_count, angle))
    if support.type == "rocker":
        a, d = support.half_spacing, support.axle_height
        assert a is not None and d is not None, "a rocker has a half spacing and an axle height"
        local = np.array([[-a, d], [a, d]])
        c, s = math.cos(angle), math.sin(angle)
        rotated = local @ np.array([[c, s], [-s, c]])
        return np.asarray(support.pivot, dtype=float) + rotated
    if support.type in ("fixed", "sprung"):  # sheave_top is the contact: a hold-down roller's bottom
        centres = np.column_stack([support.sheave_x, np.asarray(support.sheave_top) - support.side_sign * r])
        if lift is not None:
            centres[:, 1] += lift
        return centres
    return np.zeros((0, 2))


def contact_points(support: Support, centres: np.ndarray, angle: float = 0.0) -> np.ndarray:
    """Nominal contact points [x, y] (the sheave tops, hold-down rollers' bottoms, rotated with a rocker or
    every beam of a battery), m."""
    turning = support.type in ("rocker", "battery")
    up = np.array([-math.sin(angle), math.cos(angle)]) if turning else np.array([0.0, 1.0])
    return centres + support.side_sign * support.sheave_radius * up


def all_contact_points(scenario: Scenario) -> np.ndarray:
    """Nominal contact points [x, y] of every tower's sheaves unloaded, left to right over all towers, m."""
    points = [contact_points(s, sheave_centres(s)) for s in scenario.towers]
    return np.concatenate(points) if points else np.zeros((0, 2))


def mesh(scenario: Scenario) -> tuple[np.ndarray, set[int]]:
    """Reference x of the cable mesh points, m, and the indices of the points
    moved onto the sheave contact points (the rope kinks there)."""
    span, count = scenario.rope.span, scenario.mbs.elements
    x = np.linspace(0.0, span, count + 1)
    moved = set()
    for xc in all_contact_points(scenario)[:, 0]:
        i = int(np.argmin(np.abs(x - xc)))
        if not 0 < i < count or i in moved:
            raise ScenarioError(
                f"mbs.elements: {count} elements give the sheave at x = {xc:g} m no node of its "
                "own (it is too near an anchor or another sheave); use more elements"
            )
        x[i] = xc
        moved.add(i)
    return x, moved


def _string_shape(x: np.ndarray, scenario: Scenario, supports: list[tuple[float, float]]) -> np.ndarray:
    """Constant-tension string through rigid points, under self-weight and the
    static cabin load in its sub-span (an estimate to start Newton from)."""
    rope, g = scenario.rope, scenario.simulation.gravity
    pts = sorted([(0.0, 0.0), *supports, (rope.span, rope.right_height)])
    px, py = np.array([p[0] for p in pts]), np.array([p[1] for p in pts])
    w = np.interp(x, px, py)
    k = np.clip(np.searchsorted(px, x, side="right") - 1, 0, len(px) - 2)
    a, b = px[k], px[k + 1]
    w += rope.mass_per_length * rope.chord_factor * g * (x - a) * (x - b) / (2 * rope.tension)
    for cabin in scenario.cabins:  # each cabin's load in its sub-span
        if cabin.load == "none" or cabin.position >= rope.span:
            continue
        j = min(int(np.searchsorted(px, cabin.position, side="right")) - 1, len(px) - 2)
        a, b, xp = px[j], px[j + 1], cabin.position
        if b > a:
            load = cabin.mass * g / rope.tension
            green = np.where(x <= xp, (x - a) * (b - xp), (xp - a) * (b - x)) / (b - a)
            w -= np.where((x >= a) & (x <= b), load * green, 0.0)
    return w


def start_shape(scenario: Scenario, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start deflection and slope at ``x``: the string pressed START_PENETRATION
    into every unloaded sheave from above (into every hold-down roller from below;
    never through one)."""
    supports = [
        (float(px), float(py) - support.side_sign * START_PENETRATION)
        for support in scenario.towers
        for px, py in contact_points(support, sheave_centres(support))
    ]
    delta = 1.0e-6 * scenario.rope.span
    w = _string_shape(x, scenario, supports)
    slope = (_string_shape(x + delta, scenario, supports) - _string_shape(x - delta, scenario, supports)) / (2 * delta)
    return w, slope
