"""Bounds on the size of a run, checked from the resolved input before any solving.

Each family estimates its run (``FamilyEntry.estimate``) as a list of
:class:`Estimate`: memory of its arrays, time steps, output samples, each
naming the keys that drive it. A run above a limit is bad input (exit 2) that
``--allow-large`` overrides. The estimates are deliberately simple sums of the
largest arrays; they exist to refuse in under a second what cannot fit, not
to predict the last megabyte.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Limit:
    """One bound with its reason."""

    quantity: str
    value: float
    unit: str
    reason: str


#: The limits by quantity (the README's "Size limits" repeats them).
LIMITS: dict[str, Limit] = {
    "memory": Limit(
        "memory",
        2.0 * 2**30,
        "bytes",
        "2 GiB: a validation runs two models at once on a shared 2-core machine; the built-in "
        "scenarios need under 100 MB per run, so 2 GiB is 20x headroom and still leaves room "
        "for the second worker, the report and other users",
    ),
    "steps": Limit(
        "steps",
        1.0e6,
        "time steps",
        "10^6 steps: 200x the reference run's 5000 multibody steps; at the measured 5 ms per "
        "step of either model on the reference this is about 1.5 h of solving",
    ),
    "samples": Limit(
        "samples",
        1.0e6,
        "output samples",
        "10^6 samples: 2000 s at the default 2 ms output step; timeseries.csv is then about "
        "150 MB and the space-time map alone 1.6 GB at its default 201 points",
    ),
}

#: Bytes of one float64.
FLOAT = 8
#: Copies of the per-output arrays alive at once: the solver's history, the
#: result's arrays, and the copy written (CSV text or cache archive).
COPIES = 3


@dataclass(frozen=True)
class Estimate:
    """One estimated size of a run."""

    quantity: str
    """A key of LIMITS."""
    value: float
    keys: str
    """The scenario keys that drive it, for the message."""


def samples(duration: float, output_step: float) -> float:
    """Output samples of a run, duration / output_step + 1 (no rounding: huge values stay finite)."""
    return duration / output_step + 1.0


def size_problems(model: str, estimates: list[Estimate], allow_large: bool = False) -> list[str]:
    """One sentence per estimate above its limit (none with ``allow_large``)."""
    if allow_large:
        return []
    problems = []
    for e in estimates:
        limit = LIMITS[e.quantity]
        if e.value > limit.value:
            problems.append(
                f"{e.keys}: the {model} run needs about {_amount(e.value, limit.unit)} "
                f"{_noun(limit.unit)}, above the limit of {_amount(limit.value, limit.unit)} "
                "(--allow-large runs it anyway)"
            )
    return problems


def _amount(value: float, unit: str) -> str:
    return f"{value / 2**30:.3g} GiB" if unit == "bytes" else f"{value:.3g}"


def _noun(unit: str) -> str:
    return "of memory" if unit == "bytes" else unit
