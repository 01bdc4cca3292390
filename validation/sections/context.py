"""What every section reads: the scenario, the settings, the finished runs."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from ropeway_spec.family import families
from ropeway_spec.results import DynamicResult, StaticResult
from ropeway_spec.scenario import Scenario
from validation.cache import RunSpec
from validation.checks import Check
from validation.runs import RunRecord

#: The two formulations, in the order "value, reference" of every cross-check
#: (the rope's rows of the family table).
MODELS = tuple(families("ropeway"))

#: --quick: coarse discretisations, same physics (a smoke check, not a validation).
QUICK_SETTINGS = {"galerkin.modes": 32, "mbs.elements": 50, "mbs.step": 2.0e-3, "simulation.output_step": 0.004}


def quick(scenario: Scenario) -> Scenario:
    """The coarse --quick settings applied to a scenario."""
    return scenario.with_values(**QUICK_SETTINGS)


@dataclass
class Context:
    """The validated scenario, the settings and the runs, shared by all sections."""

    scenario: Scenario
    quick: bool
    out_dir: Path
    records: dict[str, RunRecord] = field(default_factory=dict)

    @property
    def fig_dir(self) -> Path:
        """Folder of the figures and their CSV files."""
        return self.out_dir / "figures"

    def settle(self, scenario: Scenario) -> Scenario:
        """A scenario of a section with the --quick settings applied when asked."""
        return quick(scenario) if self.quick else scenario

    def dynamic_spec(self, model: str) -> RunSpec:
        """The dynamic run of the validated scenario by one model (section 2's run)."""
        return RunSpec(model, "dynamic", self.scenario)

    def result(self, spec: RunSpec) -> StaticResult | DynamicResult | None:
        """The result of a planned run, None when it failed."""
        record = self.records.get(spec.key())
        return None if record is None else record.result

    def static(self, spec: RunSpec) -> StaticResult | None:
        """The result of a planned static run, None when it failed."""
        result = self.result(spec)
        assert result is None or isinstance(result, StaticResult), f"{spec.label}: not a static result"
        return result

    def dynamic(self, spec: RunSpec) -> DynamicResult | None:
        """The result of a planned dynamic run, None when it failed."""
        result = self.result(spec)
        assert result is None or isinstance(result, DynamicResult), f"{spec.label}: not a dynamic result"
        return result

    def error(self, spec: RunSpec) -> str:
        """Why a planned run has no result."""
        record = self.records.get(spec.key())
        if record is None:
            return "not run"
        return f"{type(record.error).__name__}: {record.error}" if record.error else "no result"

    def failed(self, section: str, name: str, spec: RunSpec) -> Check:
        """A failed check standing for a run that did not produce a result."""
        return Check(
            section,
            f"{name}: run failed",
            "",
            math.nan,
            math.nan,
            math.inf,
            0.0,
            "absolute",
            f"{spec.label}: {self.error(spec)}",
        )
