"""One compared quantity of a validation: the record behind metrics.json rows.

Every check holds both values, their difference as measured, the tolerance,
pass or fail, and a sentence on how it was computed. The functions that make
checks (``validation.metrics``) are the same ones the tests call.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any


@dataclass(frozen=True)
class Check:
    """A value held against a reference with a tolerance."""

    section: str
    """Report section it belongs to (e.g. "static", "dynamic", "cableway")."""
    name: str
    """What is compared, e.g. "max sag, cabin at 25 m"."""
    unit: str
    """Unit of value and reference."""
    value: float
    """The value under test (usually the first formulation)."""
    reference: float
    """What it is held against (exact solution or the other formulation)."""
    difference: float
    """The measured difference in the sense of ``measure``."""
    tolerance: float
    """Largest accepted difference in the same sense."""
    measure: str
    """"absolute" (unit), "relative" (of |reference|) or "relative to peak"."""
    how: str
    """How both values and the difference were computed."""

    @property
    def passed(self) -> bool:
        """True when the difference is finite and within the tolerance."""
        return math.isfinite(self.difference) and abs(self.difference) <= self.tolerance

    def to_dict(self) -> dict[str, Any]:
        """The metrics.json row (with ``passed``)."""
        return asdict(self) | {"passed": self.passed}


def absolute(section: str, name: str, unit: str, value: float, reference: float, tolerance: float, how: str) -> Check:
    """A check on the absolute difference value - reference."""
    return Check(section, name, unit, value, reference, value - reference, tolerance, "absolute", how)


def relative(
    section: str,
    name: str,
    unit: str,
    value: float,
    reference: float,
    tolerance: float,
    how: str,
    scale: float | None = None,
) -> Check:
    """A check on (value - reference) / scale, scale = |reference| unless given."""
    scale = abs(reference) if scale is None else abs(scale)
    diff = (value - reference) / scale if scale > 0 else (0.0 if value == reference else math.inf)
    measure = "relative" if scale == abs(reference) else "relative to peak"
    return Check(section, name, unit, value, reference, diff, tolerance, measure, how)
