"""Convergence studies: observed order and Richardson estimate of the converged value.

A study runs one model on one scenario at a sequence of resolutions (Galerkin
modes; multibody elements or time step), takes scalar quantities of each run
(static sag, angle and forces; dynamic peaks), and for each quantity fits the
observed order p from the successive differences, |q_i - q_i+1| ~ h_i^p (a
least-squares line in log-log), and extrapolates the two finest levels,
q* = q_f + (q_f - q_c) / ((h_c / h_f)^p - 1) (the finest value when p is
outside ORDER_RANGE). The same functions serve the slow tests and the report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ropeway_spec.results import DynamicResult
from ropeway_spec.scenario import Scenario
from validation import tolerances
from validation.cache import RunSpec
from validation.filters import lowpass

#: Resolution levels of each study (full validation, --quick) as factors of the
#: scenario's own setting (on the reference: 16..256 modes, 50..400 elements,
#: steps 2 ms..0.25 ms; --quick, about its coarse settings 32 modes, 50 elements,
#: 2 ms: 16..64, 50..200, 4..1 ms). MBS steps must divide the output step, so
#: they halve from it; a quarter of the elements is the coarsest rope that still
#: gives every sheave a node of its own on the built-ins.
FACTORS = {
    "galerkin.modes": ((0.125, 0.25, 0.5, 1.0, 2.0), (0.5, 1.0, 2.0)),
    "mbs.elements": ((0.25, 0.5, 1.0, 2.0), (1.0, 2.0, 4.0)),
    "mbs.step": ((2.0, 1.0, 0.5, 0.25), (2.0, 1.0, 0.5)),
}
STUDIES = (("galerkin", "galerkin.modes"), ("mbs", "mbs.elements"), ("mbs", "mbs.step"))

#: Largest distance of the default setting from the converged value, per kind
#: of quantity (tolerances.CONVERGED_TOLERANCE, where the reason is).
CONVERGED_TOLERANCE = tolerances.CONVERGED_TOLERANCE


def resolution(parameter: str, value: float, span: float) -> float:
    """The mesh size h of a level: L / N for modes and elements, the step for time."""
    return value if parameter == "mbs.step" else span / value


def levels(parameter: str, quick: bool, scenario: Scenario) -> tuple[float, ...]:
    """The resolution levels of a study: FACTORS times the scenario's setting (whole modes and elements)."""
    section, key = parameter.split(".")
    base = getattr(getattr(scenario, section), key)
    factors = FACTORS[parameter][1 if quick else 0]
    if parameter == "mbs.step":
        return tuple(base * f for f in factors)
    return tuple(max(1, round(base * f)) for f in factors)


def study_specs(model: str, parameter: str, scenario: Scenario, values: tuple[float, ...]) -> list[RunSpec]:
    """The dynamic runs of a study, coarse to fine."""
    return [RunSpec(model, "dynamic", scenario.with_values(**level_values(parameter, v, scenario))) for v in values]


def level_values(parameter: str, value: float, scenario: Scenario) -> dict[str, float]:
    """The settings of one level: the parameter, and for the elements of a graded multibody mesh the
    fine elements at the towers refined by the same factor (the whole mesh, not its long elements only)."""
    out: dict[str, float] = {parameter: value}
    fine = scenario.mbs.tower_element_length
    if parameter == "mbs.elements" and fine > 0:
        out["mbs.tower_element_length"] = fine * scenario.mbs.elements / value
    return out


def quantities(r: DynamicResult, with_rocker: bool) -> dict[str, tuple[str, float]]:
    """Scalar quantities of a run: name -> (kind, value); kind selects the tolerance.

    Kinds: "static", "dynamic", "filtered force", "raw force" (not gated:
    penalty-contact peaks are not expected to converge). Dynamic peaks are
    taken over the checked window of the cross-checks (the cabin until
    ANCHOR_EXCLUSION_M before the right anchor); filtering uses the whole run.
    """
    keep = r.cabin_x <= r.map_x[-1] - tolerances.ANCHOR_EXCLUSION_M
    q = {
        "static max |w| [m]": ("static", float(np.max(np.abs(r.static.w)))),
        "peak |w| under cabin [m]": ("dynamic", float(np.max(np.abs(r.rope_w_at_cabin[keep])))),
    }
    if with_rocker:
        q["static rocker angle [rad]"] = ("static", r.static.rocker_angle)
        q["peak |rocker angle| [rad]"] = ("dynamic", float(np.max(np.abs(r.rocker_angle[keep]))))
    for i in range(r.sheave_forces.shape[1]):
        force = r.sheave_forces[:, i]
        q[f"static sheave {i + 1} force [N]"] = ("static", float(r.static.sheave_forces[i]))
        q[f"peak sheave {i + 1} force, filtered [N]"] = ("filtered force", float(np.max(lowpass(r.t, force)[keep])))
        q[f"peak sheave {i + 1} force, raw [N]"] = ("raw force", float(np.max(force[keep])))
    return q


def observed_order(h: np.ndarray, q: np.ndarray) -> float:
    """Least-squares slope of log|q_i - q_i+1| against log h_i; nan when undefined.

    Undefined: fewer than three levels, a zero difference (converged to
    rounding), or differences that do not shrink (slope <= 0).
    """
    h, q = np.asarray(h, dtype=float), np.asarray(q, dtype=float)
    diffs = np.abs(np.diff(q))
    if len(q) < 3 or np.any(diffs == 0) or not np.all(np.isfinite(diffs)):
        return math.nan
    slope = float(np.polyfit(np.log(h[:-1]), np.log(diffs), 1)[0])
    return slope if slope > 0 else math.nan


#: Observed orders outside this range are not trusted for extrapolation: below
#: 0.5 the levels are not in the asymptotic range (or at the noise floor) and
#: 1 / (r^p - 1) would amplify noise tenfold; above 8 the differences vanish
#: faster than any discretisation here converges. The finest value is then
#: the estimate.
ORDER_RANGE = (0.5, 8.0)


def richardson(h: np.ndarray, q: np.ndarray, order: float) -> float:
    """Richardson estimate from the two finest levels; the finest value for an untrusted order."""
    if not (math.isfinite(order) and ORDER_RANGE[0] <= order <= ORDER_RANGE[1]):
        return float(q[-1])
    ratio = (h[-2] / h[-1]) ** order
    return float(q[-1] + (q[-1] - q[-2]) / (ratio - 1.0))


@dataclass(frozen=True)
class Trend:
    """One quantity of one study."""

    quantity: str
    kind: str
    h: np.ndarray
    values: np.ndarray
    order: float
    estimate: float

    def distance(self, value: float) -> float:
        """Relative distance of ``value`` from the estimate."""
        scale = abs(self.estimate)
        return abs(value - self.estimate) / scale if scale > 0 else abs(value)

    @property
    def finest_change(self) -> float:
        """Relative change between the two finest levels."""
        return self.distance_between(self.values[-1], self.values[-2])

    def distance_between(self, a: float, b: float) -> float:
        scale = max(abs(a), abs(b))
        return abs(a - b) / scale if scale > 0 else 0.0


def analyse(h: list[float], runs: list[DynamicResult], with_rocker: bool) -> list[Trend]:
    """The trend of every quantity over the levels (coarse to fine)."""
    per_run = [quantities(r, with_rocker) for r in runs]
    h_arr = np.asarray(h, dtype=float)
    trends = []
    for name, (kind, _) in per_run[0].items():
        values = np.array([q[name][1] for q in per_run])
        order = observed_order(h_arr, values)
        trends.append(Trend(name, kind, h_arr, values, order, richardson(h_arr, values, order)))
    return trends
