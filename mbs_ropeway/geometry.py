"""Scenario geometry the multibody model needs: sheaves, mesh, start shape.

Pure functions of the scenario (no Exudyn): the unloaded sheave centres and
contact points, the node positions of the cable mesh and the start shape of
the rope above every sheave.
"""

from __future__ import annotations

import math

import numpy as np

from mbs_ropeway import battery
from ropeway_spec.errors import ScenarioError, SolverError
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
    turning = support.turns
    up = np.array([-math.sin(angle), math.cos(angle)]) if turning else np.array([0.0, 1.0])
    return centres + support.side_sign * support.sheave_radius * up


def start_angle(scenario: Scenario, support: Support) -> float:
    """Angle every beam of a rocker or battery starts the static solve at, rad: the mean of the
    angles of the two chords from its level contact points to its neighbours' (the towers beside it,
    or the anchors). On an inclined line a battery lies along the rope (up to 11 deg on a trial
    440 m line rising 60 m); started level, its rollers would stand decimetres off the start shape and Newton would
    not find it. 0 with mbs.material_mesh = false (the earlier start)."""
    if not support.turns or not scenario.mbs.material_mesh:
        return 0.0
    rope, towers = scenario.rope, scenario.towers
    points = [(0.0, 0.0)] + [tuple(contact_points(t, sheave_centres(t)).mean(axis=0)) for t in towers]
    points.append((rope.span, rope.right_height))
    k = next(i for i, t in enumerate(towers) if t is support) + 1
    (x0, y0), (x1, y1), (x2, y2) = points[k - 1], points[k], points[k + 1]
    return 0.5 * (math.atan2(y1 - y0, x1 - x0) + math.atan2(y2 - y1, x2 - x1))


def start_points(scenario: Scenario, support: Support) -> np.ndarray:
    """Nominal contact points [x, y] of one tower's sheaves at the start angle, m."""
    angle = start_angle(scenario, support)
    return contact_points(support, sheave_centres(support, angle), angle)


def all_contact_points(scenario: Scenario) -> np.ndarray:
    """Nominal contact points [x, y] of every tower's sheaves at the start angle, left to right over all towers,
    m."""
    points = [start_points(scenario, s) for s in scenario.towers]
    return np.concatenate(points) if points else np.zeros((0, 2))


def hinge_materials(scenario: Scenario) -> np.ndarray:
    """Reference x of the material on each contact point of :func:`all_contact_points`, m: the
    hinges' mesh points (:func:`material_map`)."""
    at, material = material_map(scenario)
    return np.interp(all_contact_points(scenario)[:, 0], at, material)


def shifted_mesh(scenario: Scenario, shift: np.ndarray) -> tuple[np.ndarray, set[int], np.ndarray]:
    """:func:`mesh` with every hinge moved by ``shift`` (reference x, m, one per contact point of
    :func:`all_contact_points`), the points between them by the shifts interpolated linearly in
    reference x (0 at both anchors); returns (mesh points, hinge indices, each contact point's hinge
    material), m.

    The settled hinges' mesh (mbs_ropeway.static.settle): the same elements, each a few mm longer
    or shorter, so a graded mesh stays graded (its neighbours' ratio within GRADING, checked).
    """
    x, moved = mesh(scenario)
    hinges = hinge_materials(scenario)
    order = np.argsort(hinges, kind="stable")
    knots = np.concatenate([[0.0], hinges[order], [x[-1]]])
    values = np.concatenate([[0.0], np.asarray(shift, dtype=float)[order], [0.0]])
    moved_x = x + np.interp(x, knots, values)
    lengths = np.diff(moved_x)
    graded = scenario.mbs.tower_element_length > 0
    if np.any(lengths <= 0.0) or (graded and _largest_ratio(lengths) > GRADING):
        raise SolverError(
            f"mbs.settle_hinges: hinges moved by up to {np.max(np.abs(shift)) * 1e3:.3g} mm spoil the mesh "
            f"(neighbouring element lengths {_largest_ratio(lengths):.4g} apart); use mbs.settle_hinges = false"
        )
    index = np.array(sorted(moved), dtype=int)
    return moved_x, moved, _on_mesh(hinges + shift, moved_x, index)


def _largest_ratio(lengths: np.ndarray) -> float:
    """Largest ratio of neighbouring ``lengths``, 1."""
    if len(lengths) < 2:
        return 1.0
    return float(np.max(np.maximum(lengths[1:] / lengths[:-1], lengths[:-1] / lengths[1:])))


def _on_mesh(materials: np.ndarray, x: np.ndarray, index: np.ndarray) -> np.ndarray:
    """Each material replaced by the hinge mesh point it lies on (equal to rounding; the contacts
    find their two elements by it), m."""
    if len(index) == 0:
        return materials
    return x[index[np.argmin(np.abs(x[index][None, :] - materials[:, None]), axis=1)]]


def mesh(scenario: Scenario) -> tuple[np.ndarray, set[int]]:
    """Reference x of the cable mesh points, m, and the indices of the points
    moved onto the sheave contact points (the rope kinks there): the reference x
    of the material that rests on each contact point (:func:`material_map`).
    mbs.tower_element_length > 0: the graded mesh (:func:`graded_mesh`)."""
    if scenario.mbs.tower_element_length > 0:
        return graded_mesh(scenario)
    span, count = scenario.rope.span, scenario.mbs.elements
    x = np.linspace(0.0, span, count + 1)
    at, material = material_map(scenario)
    moved = set()
    for xc in all_contact_points(scenario)[:, 0]:
        xm = float(np.interp(xc, at, material))
        i = int(np.argmin(np.abs(x - xm)))
        if not 0 < i < count or i in moved:
            raise ScenarioError(
                f"mbs.elements: {count} elements give the sheave at x = {xc:g} m no node of its "
                "own (it is too near an anchor or another sheave); use more elements or a graded mesh "
                "(mbs.tower_element_length)"
            )
        x[i] = xm
        moved.add(i)
    return x, moved


#: Largest ratio of neighbouring element lengths in a graded mesh (the tests hold it).
GRADING = 1.25
#: Growth rate of the graded mesh's target element length with the distance beyond a tower's zone, 1:
#: an element length growing linearly at rate ln(q) makes each element q times its neighbour
#: (q = 1.2, leaving room below GRADING for the joins at the contact points).
GROWTH = math.log(1.2)
#: Share by which an element may exceed its target length in a graded mesh: the material between two
#: rollers 2 m apart is a few micrometres longer, and 8 elements of 0.25 m still suffice there.
LENGTH_SLACK = 1.0e-3
#: Nearest two contact points (or a contact point and an anchor) may lie in a graded mesh, m.
MIN_CONTACT_GAP = 1.0e-3
#: Passes that shorten the elements beside a contact point whose two sides differ by more than GRADING.
GRADING_PASSES = 20


def tower_zones(scenario: Scenario, at: np.ndarray, material: np.ndarray) -> list[tuple[float, float]]:
    """Each tower's fine zone in the reference x of the material, m: from its leftmost contact point's
    material less mbs.tower_zone to its rightmost's plus mbs.tower_zone (towers without sheaves have none)."""
    zones = []
    for support in scenario.towers:
        points = start_points(scenario, support)
        if len(points):
            xm = np.interp(points[:, 0], at, material)
            zones.append((float(xm.min()) - scenario.mbs.tower_zone, float(xm.max()) + scenario.mbs.tower_zone))
    return zones


def graded_mesh(scenario: Scenario) -> tuple[np.ndarray, set[int]]:
    """The graded mesh of mbs.tower_element_length > 0: (reference x of the mesh points, m; indices
    of the points on the contact points), as :func:`mesh`.

    Every contact point's material is a mesh point; between them (and the anchors) the elements
    follow a target length: mbs.tower_element_length over each tower's zone (:func:`tower_zones`)
    and one such length beyond it (so an element reaching into the zone is no longer), then growing
    by the rate GROWTH with the distance up to span / mbs.elements. Each stretch between two
    contact points (or a contact point and an anchor) gets the fewest elements of at most their
    target length (within LENGTH_SLACK), spread by equal shares of the integral of 1 / target
    length: neighbours differ by about 1.2 at most inside a stretch. Where the two stretches beside a
    contact point then differ by more than GRADING (a short stretch between two close sheaves),
    the target there is lowered to the shorter side's length and the mesh made again.
    """
    span, settings = scenario.rope.span, scenario.mbs
    coarse = span / settings.elements
    fine = min(settings.tower_element_length, coarse)
    at, material = material_map(scenario)
    contacts_x = all_contact_points(scenario)[:, 0]
    contacts = np.interp(contacts_x, at, material)
    order = np.argsort(contacts, kind="stable")
    breaks = np.concatenate([[0.0], contacts[order], [span]])
    for k, gap in enumerate(np.diff(breaks)):
        if gap < MIN_CONTACT_GAP:
            xc = contacts_x[order[min(k, len(order) - 1)]]
            raise ScenarioError(
                f"mbs.tower_element_length: the sheave at x = {xc:g} m lies within {MIN_CONTACT_GAP * 1e3:g} mm "
                "of an anchor or another sheave and gets no node of its own"
            )
    zones = tower_zones(scenario, at, material)
    caps = np.full(len(breaks), coarse)  # the target length at each contact point
    for _ in range(GRADING_PASSES):
        x = _graded_points(breaks, zones, caps, fine, coarse)
        where = np.searchsorted(x, breaks[1:-1])
        lengths = np.diff(x)
        left, right = lengths[where - 1], lengths[where]
        steep = np.maximum(left, right) > GRADING * np.minimum(left, right)
        if not steep.any():
            break
        caps[1:-1] = np.where(steep, np.minimum(left, right), caps[1:-1])
    moved = set(int(i) for i in where)
    return x, moved


#: Most elements a graded mesh is counted for by making it (:func:`element_count`).
COUNTED_ELEMENTS = 100_000


def element_count(scenario: Scenario) -> int:
    """Cable elements of the scenario's mesh: mbs.elements, or the graded mesh's count (made; where
    mbs.elements plus the towers' zones over mbs.tower_element_length is above COUNTED_ELEMENTS,
    far over the memory limit, that sum)."""
    settings = scenario.mbs
    if settings.tower_element_length <= 0:
        return settings.elements
    fine = min(settings.tower_element_length, scenario.rope.span / settings.elements)
    widths = 0.0
    for support in scenario.towers:
        points = start_points(scenario, support)[:, 0]
        widths += float(np.ptp(points)) + 2.0 * settings.tower_zone if len(points) else 0.0
    rough = settings.elements + math.ceil(widths / fine)
    if rough > COUNTED_ELEMENTS:
        return rough
    return len(graded_mesh(scenario)[0]) - 1


def _graded_points(
    breaks: np.ndarray, zones: list[tuple[float, float]], caps: np.ndarray, fine: float, coarse: float
) -> np.ndarray:
    """Mesh points over every stretch between consecutive ``breaks`` (see :func:`graded_mesh`)."""
    finest = min(fine, float(caps.min()))
    points = [breaks[:1]]
    for a, b in zip(breaks[:-1], breaks[1:]):
        s = _grid(a, b, coarse, finest, lambda s: _target(s, zones, breaks, caps, fine, coarse))
        inverse = 1.0 / _target(s, zones, breaks, caps, fine, coarse)
        integral = np.concatenate([[0.0], np.cumsum(0.5 * (inverse[1:] + inverse[:-1]) * np.diff(s))])
        count = max(1, math.ceil(integral[-1] * (1.0 - LENGTH_SLACK)))
        inner = np.interp(np.arange(1, count) * integral[-1] / count, integral, s)
        points += [inner, np.array([b])]
    return np.concatenate(points)


def _target(
    s: np.ndarray, zones: list[tuple[float, float]], breaks: np.ndarray, caps: np.ndarray, fine: float, coarse: float
) -> np.ndarray:
    """Target element length at reference x ``s``, m (see :func:`graded_mesh`)."""
    target = np.full(s.shape, coarse)
    for lo, hi in zones:
        beyond = np.maximum(np.maximum(lo - s, s - hi) - fine, 0.0)
        target = np.minimum(target, fine + GROWTH * beyond)
    for p, cap in zip(breaks[1:-1], caps[1:-1]):
        if cap < coarse:
            target = np.minimum(target, cap + GROWTH * np.abs(s - p))
    return target


def _grid(a: float, b: float, coarse: float, finest: float, target) -> np.ndarray:
    """Points from a to b at most a tenth of the target length apart (a tenth of ``coarse`` where the
    target is ``coarse`` at both ends of such a step, a tenth of ``finest`` elsewhere)."""
    s = np.linspace(a, b, max(2, math.ceil(10.0 * (b - a) / coarse) + 1))
    h = target(s)
    refine = (h[:-1] < coarse) | (h[1:] < coarse)
    per = max(1, math.ceil(coarse / finest))
    steps = np.flatnonzero(refine)
    inner = s[steps, None] + (np.arange(1, per) / per)[None, :] * (s[steps + 1] - s[steps])[:, None]
    return np.sort(np.concatenate([s, inner.ravel()]))


#: Points of the fine grid the material map is integrated on, per cable element.
MATERIAL_POINTS = 20


def material_map(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """(x, reference x of the rope's material resting there), m, on a fine grid over the span.

    The rope is longer than its chord by its sag and its kinks over the towers (0.36 m of
    self-weight sag alone on a 440 m span), and the material slides over the sheaves by that
    much in the static solve: the material at x lies at the reference x (arc length of the
    start string from the left anchor) / sqrt(1 + (h/L)^2), scaled to end at L for a fixed
    anchor. A mesh point put there lands on its sheave's contact point (mbs.material_mesh;
    false: the reference x is x). Hold-down rollers are left out of the start string here:
    whether the rope rests under them is for the static solve to find (a roller above the
    rope's line lets it drop away), and a compression tower's kink is small.
    """
    span = scenario.rope.span
    x = np.linspace(0.0, span, MATERIAL_POINTS * scenario.mbs.elements + 1)
    if not scenario.mbs.material_mesh:
        return x, x.copy()
    y = _string_shape(x, scenario, _start_supports(scenario, hold_down=False))
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))]) / scenario.rope.chord_factor
    if scenario.rope.right_anchor == "fixed":
        arc *= span / arc[-1]
    return x, arc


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


def _start_supports(scenario: Scenario, hold_down: bool = True) -> list[tuple[float, float]]:
    """The start string's support points: every contact point at the start angle, pressed
    START_PENETRATION into its sheave from above (into a hold-down roller from below; those
    left out with ``hold_down`` false)."""
    return [
        (float(px), float(py) - support.side_sign * START_PENETRATION)
        for support in scenario.towers
        if hold_down or support.side != "below"
        for px, py in start_points(scenario, support)
    ]


def start_shape(scenario: Scenario, x_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Start x, deflection and slope dw/dx of the mesh points with reference x ``x_ref``: the
    string pressed START_PENETRATION into every unloaded sheave from above (into every
    hold-down roller from below; never through one), each point where its material rests
    (:func:`material_map`)."""
    at, material = material_map(scenario)
    x = np.interp(x_ref, material, at)
    supports = _start_supports(scenario)
    delta = 1.0e-6 * scenario.rope.span
    w = _string_shape(x, scenario, supports)
    slope = (_string_shape(x + delta, scenario, supports) - _string_shape(x - delta, scenario, supports)) / (2 * delta)
    return x, w, slope
