"""The cable-way cabin's rows of the family table (light: imports no solver code)."""

from typing import Any

from ropeway_spec.family import FamilyEntry
from ropeway_spec.limits import COPIES, FLOAT, Estimate, samples

#: float64 values per output time: t, s, u, beta, excursion, energy and the six states.
VALUES_PER_SAMPLE = 12


def _outputs(c: Any) -> tuple[float, float]:
    """Output samples and their memory, bytes."""
    nt = samples(c.duration, c.output_step)
    return nt, FLOAT * COPIES * VALUES_PER_SAMPLE * nt


def estimate_ode(settings: Any, c: Any, kind: str) -> list[Estimate]:
    """Memory and output samples of an equation-of-motion run (its adaptive steps are at least the samples)."""
    nt, memory = _outputs(c)
    return [
        Estimate("memory", memory, "cableway.duration/output_step"),
        Estimate("samples", nt, "cableway.duration/output_step"),
    ]


def estimate_mbs(settings: Any, c: Any, kind: str) -> list[Estimate]:
    """Memory, time steps and output samples of a rigid-body run."""
    nt, memory = _outputs(c)
    return [
        Estimate("memory", memory, "cableway.duration/output_step"),
        Estimate("steps", c.duration / c.mbs_step, "cableway.duration/mbs_step"),
        Estimate("samples", nt, "cableway.duration/output_step"),
    ]


ODE = FamilyEntry(name="cableway-ode", system="cableway", module="cableway.ode", order=0, estimate=estimate_ode)
MBS = FamilyEntry(name="cableway-mbs", system="cableway", module="cableway.mbs", order=1, estimate=estimate_mbs)
