"""The metric functions: the same ones the tests call and the report prints.

Each function takes results (and the scenario where exact solutions need
it) and returns :class:`validation.checks.Check` records or plain numbers.
Nothing here runs a model or writes a file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TypedDict

import numpy as np

from ropeway_spec.results import LIFTOFF_FORCE, DynamicResult, StaticResult
from ropeway_spec.scenario import Scenario
from validation import exact, tolerances
from validation.checks import Check, relative
from validation.compare import DynamicPair, common_static
from validation.filters import lowpass
from validation.signals import liftoff_intervals, liftoff_time, local_maxima

PEAK = "relative to peak"


def larger_peak(a: np.ndarray, b: np.ndarray) -> float:
    """The larger of the two peak magnitudes max|a|, max|b|."""
    return float(max(np.max(np.abs(a)), np.max(np.abs(b))))


def max_difference(a: np.ndarray, b: np.ndarray) -> float:
    """Largest |a - b| on the common grid."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


def rms_difference(a: np.ndarray, b: np.ndarray) -> float:
    """Root mean square of a - b on the common grid."""
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def signed_peak(values: np.ndarray) -> float:
    """The value of largest magnitude, with its sign."""
    values = np.asarray(values, dtype=float)
    return float(values[int(np.argmax(np.abs(values)))])


def curve_check(section: str, name: str, unit: str, a: np.ndarray, b: np.ndarray, tolerance: float, how: str) -> Check:
    """max|a - b| over the larger peak; value and reference are the signed peaks."""
    scale = larger_peak(a, b)
    diff = max_difference(a, b) / scale if scale > 0 else 0.0
    return Check(
        section,
        name,
        unit,
        signed_peak(a),
        signed_peak(b),
        diff,
        tolerance,
        PEAK,
        how + "; difference = max|a - b| / larger peak",
    )


# --- static -----------------------------------------------------------------


@dataclass(frozen=True)
class StaticGap:
    """The exact modelling difference between the two formulations' statics: the frictionless rope (the
    multibody cable's: over frictionless rollers and carriages its tension keeps its magnitude, so the
    horizontal tension steps by F t at every roller and cabin, F the force, t the rope's slope; each roller's
    force reported along the rope's normal) less the string of the Galerkin model (horizontal tension S
    throughout, or stepped at the sheaves alone as galerkin.horizontal_tension says, the push as
    galerkin.roller_push says, the force's vertical component). Both are exact string polygons on the
    same towers and loads (validation.exact.tower_contacts)."""

    forces: np.ndarray
    """Per sheave, left to right, N."""
    angles: np.ndarray
    """Per beam (beam_angles order), rad."""
    how: str
    """One line on what the gap is, for the checks' descriptions."""


def static_model_gap(scenario: Scenario) -> StaticGap | None:
    """The :class:`StaticGap` of ``scenario`` (None without towers, or when a roller is off an exact polygon)."""
    if not any(t.type != "none" for t in scenario.towers):
        return None
    try:
        string_angles, string_forces, _ = exact_towers(scenario)
        rope_angles, rope_forces = _frictionless_statics(scenario)
    except ValueError:
        return None
    string = (
        "the string's stepped at the rollers alone"
        if scenario.galerkin.horizontal_tension == "stepped"
        else "the constant-S string's"
    )
    how = (
        "less the exact modelling difference (the frictionless rope's polygon, its horizontal tension stepped "
        f"by F t at every roller and cabin and its forces along the normal, less {string})"
    )
    return StaticGap(rope_forces - string_forces, rope_angles - string_angles, how)


def _frictionless_statics(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """Beam angles (rad) and sheave forces along the rope's normal (magnitudes, N) of the frictionless rope's
    exact polygon (every push normal to the rope, the tension stepped at the rollers and the cabins)."""
    r = _contacts(scenario, True, exact.Stepping(scenario.rope.right_anchor, loads=True))
    return r.angles, _sides(scenario) * r.forces * np.hypot(1.0, r.slopes)


def static_checks(
    section: str,
    label: str,
    a: StaticResult,
    b: StaticResult,
    rocker_scale: float = 0.0,
    with_rocker: bool = False,
    gap: StaticGap | None = None,
    with_beams: bool = False,
) -> list[Check]:
    """Deflection line, max sag, rocker angle (``with_rocker``) or every beam angle (``with_beams``) and each
    sheave force of ``a`` against ``b``.

    ``rocker_scale`` (rad) is the angle range the comparison is relative to
    when larger than both angles (angles near zero); each sheave force is
    relative to that sheave's own load (:func:`sheave_scale`). With ``gap``
    (b's model less a's, :class:`StaticGap`) the forces and angles of ``b``
    are compared less the gap.
    """
    pair = common_static(a, b)
    vs = f"{a.model} against {b.model}"
    less = "" if gap is None else f" ({b.model} {gap.how})"
    gap_forces = np.zeros(len(b.sheave_forces)) if gap is None else gap.forces
    gap_angles = np.zeros(max(1, len(b.beam_angles))) if gap is None else gap.angles
    checks = [
        curve_check(
            section,
            f"deflection line, {label}",
            "m",
            pair.w_a,
            pair.w_b,
            tolerances.STATIC_REL,
            f"static {vs}, both interpolated onto the union of their x grids",
        ),
        relative(
            section,
            f"max sag, {label}",
            "m",
            a.max_sag,
            b.max_sag,
            tolerances.STATIC_REL,
            f"static {vs}: -min(w) on each model's own grid, relative to the largest |w| of both lines "
            f"({larger_peak(pair.w_a, pair.w_b):.4g} m; the rope may rise over the tower)",
            scale=larger_peak(pair.w_a, pair.w_b),
        ),
    ]
    if with_rocker:
        scale = max(abs(a.rocker_angle), abs(b.rocker_angle), rocker_scale, tolerances.ROCKER_SCALE_FLOOR_RAD)
        checks.append(
            relative(
                section,
                f"rocker angle, {label}",
                "rad",
                a.rocker_angle,
                b.rocker_angle - float(gap_angles[0]),
                tolerances.STATIC_REL,
                f"static {vs}{less}, relative to {scale:.4g} rad (the larger of both angles and the "
                "largest angle over all static positions)",
                scale=scale,
            )
        )
    if with_beams:
        largest = max(float(np.max(np.abs(r.beam_angles), initial=0.0)) for r in (a, b))
        scale = max(largest, rocker_scale, tolerances.ROCKER_SCALE_FLOOR_RAD)
        for j, (pa, pb) in enumerate(zip(a.beam_angles, b.beam_angles)):
            checks.append(
                relative(
                    section,
                    f"beam {j + 1} angle, {label}",
                    "rad",
                    float(pa),
                    float(pb) - float(gap_angles[j]),
                    tolerances.STATIC_REL,
                    f"static {vs}{less}, relative to {scale:.4g} rad (the largest beam angle of both and over "
                    "all static positions)",
                    scale=scale,
                )
            )
    total = max(float(np.sum(a.sheave_forces)), float(np.sum(b.sheave_forces)))
    for i, (fa, fb) in enumerate(zip(a.sheave_forces, b.sheave_forces)):
        scale = sheave_scale(float(fa), float(fb), total)
        checks.append(
            relative(
                section,
                f"sheave {i + 1} force, {label}",
                "N",
                float(fa),
                float(fb) - float(gap_forces[i]),
                tolerances.FORCE_REL,
                f"static {vs}{less}, relative to the sheave's own load "
                f"{scale:.1f} N (the larger of both, at least "
                f"{100 * tolerances.FORCE_FLOOR_SHARE:g} % of the total support load)",
                scale=scale,
            )
        )
    return checks


def sheave_scale(fa: float, fb: float, total: float) -> float:
    """The load one sheave's force difference is relative to: the larger of its two forces, floored at
    FORCE_FLOOR_SHARE of the total support load (a lifted or nearly lifted sheave)."""
    return max(abs(fa), abs(fb), tolerances.FORCE_FLOOR_SHARE * abs(total))


def exact_static_solution(scenario: Scenario, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact constant-tension rope heights on ``x`` (absolute, m) and sheave forces (N), for support "none" or "fixed".

    Sheaves are springs of the contact stiffness at their tops (point
    contact; hold-down rollers at their bottoms, the spring pushing down), the
    cabin a point load m g at its position; on an inclined span
    the string polygon about the chord (exact.inclined_string_static).
    """
    rope, sup, g = scenario.rope, scenario.support, scenario.simulation.gravity
    if sup.type not in ("none", "fixed"):
        raise ValueError(f"no exact string solution for support type {sup.type!r}")
    springs = (
        []
        if sup.type == "none"
        else [(xs, top, sup.contact_stiffness) for xs, top in zip(sup.sheave_x, sup.sheave_top)]
    )
    loads = [(cab.position, cab.mass * g) for cab in scenario.cabins if cab.load != "none"]
    w, forces = exact.inclined_string_static(
        x, rope.span, rope.right_height, rope.tension, rope.mass_per_length, g, springs, loads
    )
    return w, sup.side_sign * forces  # magnitudes, as the models report them (hold-down rollers push down)


def exact_towers(scenario: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact statics of every tower on the string: beam angles (rad, beam_angles order), sheave forces
    (magnitudes, N) and contact points (m), left to right (exact.tower_contacts).

    The rope pushes the beams vertically or normal to itself as galerkin.roller_push says (the multibody
    circle always pushes normal). Fixed sheaves are springs of the contact stiffness at their contact points, sprung ones the contact
    in series with their spring at the unloaded contact point (their static force; the point itself
    moves by F / k_s), a rocker the one-level battery of its body and sheaves; the cabin a point load
    m g at its position.
    """
    angles, forces, points, _ = exact_towers_tension(scenario)
    return angles, forces, points


def exact_towers_tension(
    scenario: Scenario, stepped: exact.Stepping | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, exact.SteppedTension]:
    """:func:`exact_towers` and the string's horizontal tension (N): as the scenario's Galerkin model takes it
    (galerkin.horizontal_tension: S throughout, or stepped at the sheaves alone), or with ``stepped`` that
    stepped tension of a rope over frictionless sheaves (exact.tower_contacts)."""
    normal = scenario.galerkin.roller_push == "normal"  # the push as the scenario's Galerkin model takes it
    if stepped is None and scenario.galerkin.horizontal_tension == "stepped":
        stepped = exact.Stepping(scenario.rope.right_anchor, loads=False)
    r = _contacts(scenario, normal, stepped)
    return r.angles, _sides(scenario) * r.forces, r.points, r.tension


def _contacts(scenario: Scenario, normal: bool, stepped: exact.Stepping | None) -> exact.TowerStatics:
    """exact.tower_contacts of the scenario's towers, the cabins as point weights m g where they are."""
    rope, g = scenario.rope, scenario.simulation.gravity
    towers = [_exact_tower(t) for t in scenario.towers if t.type != "none"]
    loads = [(c.position, c.mass * g) for c in scenario.cabins if c.load != "none" and 0 < c.position < rope.span]
    return exact.tower_contacts(
        rope.span, rope.tension, rope.mass_per_length, g, towers, loads, rope.right_height, normal, stepped
    )


def _sides(scenario: Scenario) -> np.ndarray:
    """Each sheave's side sign (hold-down rollers -1), left to right."""
    return np.concatenate([np.full(t.sheave_count, t.side_sign) for t in scenario.towers] or [np.zeros(0)])


def _exact_tower(t) -> exact.FixedTower | exact.BatteryTower:
    """One tower of the scenario as exact.tower_contacts takes it."""
    if t.type in ("fixed", "sprung"):
        k = t.contact_stiffness
        if t.type == "sprung":
            k = k * t.spring_stiffness / (k + t.spring_stiffness)
        return exact.FixedTower(tuple((x, y, k) for x, y in zip(t.sheave_x, t.sheave_top)), t.side_sign)
    if t.type == "rocker":
        levels: tuple = ((t.half_spacing, t.axle_height, t.body_mass),)
    else:
        levels = tuple((lv.half_spacing, lv.axle_height, lv.mass) for lv in t.level)
    return exact.BatteryTower(tuple(t.pivot), levels, t.sheave_radius, t.sheave_mass, t.contact_stiffness, t.side_sign)


def exact_static_checks(section: str, label: str, scenario: Scenario, r: StaticResult) -> list[Check]:
    """A static result against the exact constant-tension string with point supports (deflections about the chord)."""
    w_exact, f_exact = exact_static_solution(scenario, r.x)
    chord = scenario.rope.chord_slope * r.x
    w_model, w_exact = r.w - chord, w_exact - chord
    how = (
        f"{r.model} against the exact string (Green's functions, supports as springs of the contact "
        "stiffness at the sheave tops), on the model's own x grid"
    )
    checks = [
        curve_check(section, f"deflection line, {label}", "m", w_model, w_exact, tolerances.STATIC_REL, how),
        relative(
            section, f"max sag, {label}", "m", r.max_sag, max(0.0, -float(np.min(w_exact))), tolerances.STATIC_REL, how
        ),
    ]
    for k, cab in enumerate(c for c in scenario.cabins if c.load != "none"):
        xc = cab.position
        tag = "" if len(scenario.cabins) == 1 else f" {k + 1}"
        checks.append(
            relative(
                section,
                f"w under cabin{tag}, {label}",
                "m",
                float(np.interp(xc, r.x, w_model)),
                float(np.interp(xc, r.x, w_exact)),
                tolerances.STATIC_REL,
                how,
            )
        )
    total = float(np.sum(f_exact))
    for i, (fm, fe) in enumerate(zip(r.sheave_forces, f_exact)):
        scale = sheave_scale(float(fm), float(fe), total)
        checks.append(
            relative(
                section,
                f"sheave {i + 1} force, {label}",
                "N",
                float(fm),
                float(fe),
                tolerances.FORCE_REL,
                how + f"; relative to the sheave's own load {scale:.1f} N",
                scale=scale,
            )
        )
    return checks


def rocker_moment_check(section: str, label: str, scenario: Scenario, r: StaticResult) -> Check:
    """Moment balance of the rocker about its pivot at a static solution (the rocker tower's sheaves among
    several towers)."""
    tower = next(i for i, t in enumerate(scenario.towers) if t.type == "rocker")
    sup, first = scenario.towers[tower], sum(t.sheave_count for t in scenario.towers[:tower])
    mine = slice(first, first + sup.sheave_count)
    assert sup.pivot is not None and sup.axle_height is not None and sup.half_spacing is not None, "not a rocker"
    moment = exact.rocker_moment(
        sup.side_sign * np.asarray(r.sheave_forces)[mine],  # up on the rope (hold-down rollers push down)
        np.asarray(r.sheave_points).reshape(-1, 2)[mine],
        sup.pivot,
        r.rocker_angle,
        sup.axle_height,
        sup.body_mass + 2 * sup.sheave_mass,
        scenario.simulation.gravity,
    )
    scale = max(float(np.max(np.asarray(r.sheave_forces)[mine])), 1.0) * sup.half_spacing
    return Check(
        section,
        f"rocker moment balance, {label} ({r.model})",
        "N m",
        moment,
        0.0,
        moment / scale,
        tolerances.MOMENT_REL,
        "relative to the moment F_max a of one sheave force",
        "sum of the vertical sheave forces' moments at their contact points and the rocker weight's "
        "moment about the pivot, as validation.exact.rocker_moment",
    )


# --- dynamic ----------------------------------------------------------------

DYNAMIC_TOLERANCE = {
    "deflection": tolerances.DYNAMIC_REL,
    "angle": tolerances.DYNAMIC_REL,
    "filtered force": tolerances.FILTERED_FORCE_REL,
}


def checked_window(pair: DynamicPair, span: float) -> np.ndarray:
    """Samples that dynamic checks use: until the cabin is within ANCHOR_EXCLUSION_M of the right anchor."""
    return np.asarray(pair.cabin_x) <= span - tolerances.ANCHOR_EXCLUSION_M


def dynamic_checks(
    section: str,
    pair: DynamicPair,
    names: tuple[str, ...],
    span: float,
    label: str = "",
    tolerance: float | dict[str, float] | None = None,
) -> list[Check]:
    """Checks of every signal except raw forces (not converged, reported only), on the checked window.

    ``tolerance`` replaces the per-kind tolerance: one number for every
    signal (solver cross-checks) or a table by kind (convergence).
    """
    table = (
        DYNAMIC_TOLERANCE
        if tolerance is None
        else (tolerance if isinstance(tolerance, dict) else dict.fromkeys(DYNAMIC_TOLERANCE, tolerance))
    )
    suffix = f", {label}" if label else ""
    keep = checked_window(pair, span)
    end = float(pair.t[keep][-1]) if keep.any() else 0.0
    return [
        curve_check(
            section,
            s.name + suffix,
            s.unit,
            s.a[keep],
            s.b[keep],
            table[s.kind],
            f"{names[0]} against {names[1]} on the common output grid (asserted equal), t <= {end:.3f} s "
            f"(cabin until {tolerances.ANCHOR_EXCLUSION_M:g} m before the right anchor)",
        )
        for s in pair.signals
        if s.kind in DYNAMIC_TOLERANCE
    ]


class PeakRow(TypedDict):
    """One signal's row of :func:`peak_rows`."""

    signal: str
    unit: str
    kind: str
    peak_a: float
    t_peak_a: float
    peak_b: float
    t_peak_b: float
    rms_diff: float
    max_diff: float
    max_diff_rel: float
    max_diff_all: float


def peak_rows(pair: DynamicPair, keep: np.ndarray | None = None) -> list[PeakRow]:
    """Per signal: each run's signed peak and its time, RMS and max difference (on the ``keep`` samples).

    ``max_diff_all`` is the largest difference over the whole run.
    """
    keep = np.ones(len(pair.t), dtype=bool) if keep is None else np.asarray(keep)
    t = pair.t[keep]
    rows: list[PeakRow] = []
    for s in pair.signals:
        a, b = s.a[keep], s.b[keep]
        ia, ib = int(np.argmax(np.abs(a))), int(np.argmax(np.abs(b)))
        scale = larger_peak(a, b)
        rows.append(
            {
                "signal": s.name,
                "unit": s.unit,
                "kind": s.kind,
                "peak_a": float(a[ia]),
                "t_peak_a": float(t[ia]),
                "peak_b": float(b[ib]),
                "t_peak_b": float(t[ib]),
                "rms_diff": rms_difference(a, b),
                "max_diff": max_difference(a, b),
                "max_diff_rel": max_difference(a, b) / scale if scale > 0 else 0.0,
                "max_diff_all": max_difference(s.a, s.b),
            }
        )
    return rows


class LiftoffRow(TypedDict):
    """One sheave's row of :func:`liftoff_summary`."""

    sheave: int
    intervals: list[list[float]]
    min_force: float
    t_min: float
    cabin_x_min: float
    cabins_x_min: list[float]
    """Every cabin's x at t_min, m (cabin order; one entry with one cabin)."""


# --- lift-off -----------------------------------------------------------------


def sheave_label(scenario: Scenario, sheave: int) -> str:
    """How the report names sheave ``sheave`` (1-based over all towers): ``sheave 3``, and with several
    towers ``tower 2 roller 1 (sheave 3)``."""
    if len(scenario.towers) == 1:
        return f"sheave {sheave}"
    tower, roller = scenario.roller_towers()[sheave - 1]
    return f"tower {tower} roller {roller} (sheave {sheave})"


def liftoff_summary(r: DynamicResult) -> list[LiftoffRow]:
    """Per sheave: lift-off intervals (s), smallest load (N) with its time and cabin position."""
    rows: list[LiftoffRow] = []
    for i in range(r.sheave_forces.shape[1]):
        force = r.sheave_forces[:, i]
        k = int(np.argmin(force))
        rows.append(
            {
                "sheave": i + 1,
                "intervals": liftoff_intervals(r.t, force),
                "min_force": float(force[k]),
                "t_min": float(r.t[k]),
                "cabin_x_min": float(r.cabin_x[k]),
                "cabins_x_min": cabin_positions(r, k),
            }
        )
    return rows


def cabin_positions(r: DynamicResult, k: int) -> list[float]:
    """Every cabin's x at output ``k``, m, in cabin order."""
    if r.cabin_count > 1:
        return [float(x) for x in r.cabins[k, :, 0]]
    return [float(r.cabin_x[k])]


def static_liftoff(r: StaticResult) -> list[int]:
    """Sheaves (1-based) without load in a static solution."""
    return [i + 1 for i, f in enumerate(r.sheave_forces) if f < LIFTOFF_FORCE]


def liftoff_agreement(section: str, a: DynamicResult, b: DynamicResult) -> list[Check]:
    """Per sheave: both runs lift off alike: the same first take-up of load and final lift-off.

    The difference is the largest time difference between the ends of the
    first and the starts of the last lift-off intervals (and their outer
    ends), inf when only one run lifts off; tolerance LIFTOFF_TIME_S.
    """
    checks = []
    for sa, sb in zip(liftoff_summary(a), liftoff_summary(b)):
        ia, ib = sa["intervals"], sb["intervals"]
        if not ia and not ib:
            diff = 0.0
        elif not ia or not ib:
            diff = math.inf
        else:
            diff = max(
                abs(ia[0][0] - ib[0][0]),
                abs(ia[0][1] - ib[0][1]),
                abs(ia[-1][0] - ib[-1][0]),
                abs(ia[-1][1] - ib[-1][1]),
            )
        final_a = ia[-1][0] if ia else math.nan
        final_b = ib[-1][0] if ib else math.nan
        checks.append(
            Check(
                section,
                f"sheave {sa['sheave']} lift-off",
                "s",
                final_a,
                final_b,
                diff,
                tolerances.LIFTOFF_TIME_S,
                "absolute",
                f"value/reference: start of the last interval with force < {LIFTOFF_FORCE:g} N "
                f"({a.model}: {len(ia)} intervals, {b.model}: {len(ib)}); difference: largest time "
                "difference of the first and the last interval's ends (inf when only one lifts off)",
            )
        )
    return checks


# --- exact dynamic ------------------------------------------------------------


def _moving_force_args(scenario: Scenario) -> tuple[float, float, float, float, float]:
    rope, cab = scenario.rope, scenario.cabin
    if scenario.has_support or cab.load != "force" or cab.position != 0.0:
        raise ValueError("the moving-force solution needs a bare string and a force entering at x = 0")
    return rope.span, rope.tension, rope.mass_per_length, cab.mass * scenario.simulation.gravity, cab.speed


def under_load_check(section: str, scenario: Scenario, r: DynamicResult) -> Check:
    """Deflection under a moving force against -P v t / (S (1 + v/c)) before the first reflection."""
    span, tension, mu, force, speed = _moving_force_args(scenario)
    keep = r.t <= exact.first_reflection_time(span, tension, mu, speed)
    w_exact = exact.moving_force_under_load(r.t[keep], tension, mu, force, speed)
    w_model = r.rope_w_at_cabin[keep] - np.interp(r.cabin_x[keep], r.static.x, r.static.w)
    return curve_check(
        section,
        f"w under a moving force, t < 2L/(c+v) ({r.model})",
        "m",
        w_model,
        w_exact,
        tolerances.MOVING_FORCE_REL,
        "deflection from the self-weight line (the static result) against the exact d'Alembert "
        "deflection under the load, on the output grid up to the first reflection",
    )


def modal_series_checks(section: str, scenario: Scenario, r: DynamicResult, modes: int = 4000) -> list[Check]:
    """Probe deflections against the modal series while the force is on the string."""
    span, tension, mu, force, speed = _moving_force_args(scenario)
    keep = r.t <= span / speed
    w_exact = exact.moving_force_modal(r.probe_x, r.t[keep], span, tension, mu, force, speed, modes=modes)
    w_model = r.probe_w[keep] - np.interp(r.probe_x, r.static.x, r.static.w)
    return [
        curve_check(
            section,
            f"w at {x:g} m under a moving force ({r.model})",
            "m",
            w_model[:, i],
            w_exact[:, i],
            tolerances.MOVING_FORCE_REL,
            f"deflection from the self-weight line against the undamped modal series ({modes} modes, "
            "closed-form quasi-static tail) while the force is on the string",
        )
        for i, x in enumerate(r.probe_x)
    ]


def frequency_checks(section: str, scenario: Scenario, model: str, frequencies: np.ndarray) -> list[Check]:
    """The lowest computed frequencies (Hz) against the pinned string with EI."""
    rope = scenario.rope
    n = np.arange(1, len(frequencies) + 1)
    f_exact = exact.string_frequencies(n, rope.span, rope.tension, rope.mass_per_length, rope.bending_stiffness)
    return [
        relative(
            section,
            f"frequency f{k} ({model})",
            "Hz",
            float(fm),
            float(fe),
            tolerances.FREQUENCY_REL,
            "eigenvalue of the model's linearised system against k_n sqrt((S + EI k_n^2)/mu)/(2 pi)",
        )
        for k, fm, fe in zip(n, frequencies, f_exact)
    ]


def fit_frequencies(t: np.ndarray, y: np.ndarray, guesses: np.ndarray) -> np.ndarray:
    """Frequencies (Hz) of a free vibration y(t) as a sum of sinusoids, by least squares.

    Each guess (Hz) is refined by variable projection: for given frequencies
    the amplitudes (cos, sin and a constant) are a linear least-squares fit,
    and the frequencies minimise its residual. Starting guesses within a few
    per cent suffice for well separated modes over many periods.
    """
    from scipy.optimize import least_squares

    t = np.asarray(t, dtype=float) - float(t[0])
    y = np.asarray(y, dtype=float)
    scale = 2 * math.pi * t

    def residual(f: np.ndarray) -> np.ndarray:
        basis = np.column_stack([np.ones_like(t)] + [g(np.outer(scale, f)) for g in (np.cos, np.sin)])
        coeffs, *_ = np.linalg.lstsq(basis, y, rcond=None)
        return basis @ coeffs - y

    fit = least_squares(residual, np.asarray(guesses, dtype=float), x_scale=0.01, xtol=1e-12, ftol=1e-14)
    return np.sort(fit.x)


# --- the moving mass -----------------------------------------------------------


def moving_mass_args(scenario: Scenario) -> tuple[float, float, float, float, float, float]:
    """(L, S, mu, m, v, g) of a mass entering a bare string at x = 0 (ValueError otherwise)."""
    rope, cab = scenario.rope, scenario.cabin
    if scenario.has_support or cab.load != "mass" or cab.position != 0.0:
        raise ValueError("the moving-mass solution needs a bare string and a mass entering at x = 0")
    return rope.span, rope.tension, rope.mass_per_length, cab.mass, cab.speed, scenario.simulation.gravity


def moving_mass_reference(scenario: Scenario, r: DynamicResult) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(keep, w, F): output times 0 < t <= 2L/(c+v) and the exact deflection and force there."""
    span, tension, mu, mass, speed, g = moving_mass_args(scenario)
    keep = (r.t > 0) & (r.t <= exact.first_reflection_time(span, tension, mu, speed))
    w, F = exact.moving_mass_under_load(r.t[keep], span, tension, mu, mass, speed, g)
    return keep, w, F


def moving_mass_checks(section: str, scenario: Scenario, r: DynamicResult) -> list[Check]:
    """Deflection under the mass and its 20 Hz filtered force against the exact pantograph solution."""
    keep, w, F = moving_mass_reference(scenario, r)
    t = r.t[keep]
    inner = (t >= t[0] + tolerances.MOVING_MASS_EDGE_S) & (t <= t[-1] - tolerances.MOVING_MASS_EDGE_S)
    m, v = scenario.cabin.mass, scenario.cabin.speed
    label = f"{m:g} kg at {v:g} m/s ({r.model})"
    return [
        curve_check(
            section,
            f"w under a moving mass, {label}",
            "m",
            r.rope_w_at_cabin[keep],
            w,
            tolerances.MOVING_MASS_DEFLECTION_REL,
            "deflection under the mass against the exact solution of the integral equation for its force "
            "(validation.exact.moving_mass_under_load), on the output grid up to the first reflection",
        ),
        curve_check(
            section,
            f"filtered force of a moving mass, {label}",
            "N",
            lowpass(t, r.cabin_force[keep])[inner],
            lowpass(t, F)[inner],
            tolerances.MOVING_MASS_FORCE_REL,
            "the mass's force on the rope, both filtered alike (20 Hz zero-phase) over the times up to the "
            "first reflection, compared one cut-off period inside both ends",
        ),
    ]


# --- metrics of one run (studies) ------------------------------------------------

#: Largest number of ringing maxima kept per run (the bifurcation diagram's points).
RINGING_MAXIMA = 40


def run_metrics(r: DynamicResult, scenario: Scenario) -> dict[str, float | str]:
    """The scalar metrics of one dynamic run, by the names of ``runs.csv``.

    Per sheave i: ``peak_sheave<i>_force`` and ``min_sheave<i>_force`` (raw,
    N), ``peak_sheave<i>_force_filtered`` (20 Hz zero-phase low-pass,
    validation.filters, N), ``dynamic_factor_sheave<i>`` (peak filtered over
    the static force with the cabin at its start, nan when that is zero) and
    ``liftoff_time_sheave<i>`` (s below LIFTOFF_FORCE); then
    ``peak_rocker_angle`` (largest |angle|, rad), ``peak_w_under_cabin``
    (largest |w| under the cabin while on the rope, m),
    ``peak_cabin_acceleration`` (m/s^2, mass and oscillator loads, nan
    otherwise) and ``rocker_ringing_maxima`` (the local maxima of the rocker
    angle after the cabin left the rope, rad, ";"-joined).
    """
    out: dict[str, float | str] = {}
    filtered = lowpass(r.t, r.sheave_forces)
    for i in range(r.sheave_forces.shape[1]):
        raw, static_force = r.sheave_forces[:, i], float(r.static.sheave_forces[i])
        peak_filtered = float(np.max(filtered[:, i]))
        out[f"peak_sheave{i + 1}_force"] = float(np.max(raw))
        out[f"min_sheave{i + 1}_force"] = float(np.min(raw))
        out[f"peak_sheave{i + 1}_force_filtered"] = peak_filtered
        out[f"dynamic_factor_sheave{i + 1}"] = peak_filtered / static_force if static_force > 0 else math.nan
        out[f"liftoff_time_sheave{i + 1}"] = liftoff_time(r.t, raw)
    on_rope = np.asarray(r.cabin_x) < scenario.rope.span
    out["peak_rocker_angle"] = float(np.max(np.abs(r.rocker_angle)))
    out["peak_w_under_cabin"] = float(np.max(np.abs(r.rope_w_at_cabin[on_rope]))) if on_rope.any() else math.nan
    out["peak_cabin_acceleration"] = cabin_acceleration_peak(r, scenario, on_rope)
    out["rocker_ringing_maxima"] = ";".join(f"{v:.6g}" for v in ringing_maxima(r, scenario))
    return out


def cabin_acceleration_peak(r: DynamicResult, scenario: Scenario, on_rope: np.ndarray) -> float:
    """Largest |vertical acceleration| of the cabin on the rope, m/s^2 (nan for force/none loads).

    From the cabin's force on the rope F (down): m a = F - m g for both the
    mass and the oscillator load (the suspension spring or the contact is
    the only other force on the cabin).
    """
    cab = scenario.cabin
    if cab.load not in ("mass", "oscillator") or not on_rope.any():
        return math.nan
    accel = np.asarray(r.cabin_force)[on_rope] / cab.mass - scenario.simulation.gravity
    return float(np.max(np.abs(accel)))


def ringing_maxima(r: DynamicResult, scenario: Scenario) -> np.ndarray:
    """Local maxima of the rocker angle (rad) once the cabin has left the rope (free ringing).

    At most RINGING_MAXIMA values, the last ones; empty without a rocker or
    when the cabin never leaves within the run.
    """
    if not scenario.one_rocker:
        return np.zeros(0)
    free = np.asarray(r.cabin_x) >= scenario.rope.span
    return local_maxima(np.asarray(r.rocker_angle)[free])[-RINGING_MAXIMA:]
