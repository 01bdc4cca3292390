"""The points of a study and the runs they make.

A point is {parameter key: value}; a run is one model on one point's
resolved scenario, keyed by the SHA-256 of model, resolved scenario and the
code version of the model and of the metrics (:func:`run_key`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from functools import cache, cached_property
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from cableway.params import Cableway
from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import Scenario
from studies.spec import Study
from validation.cache import executed_files, model_code_version

#: The modules that turn a result into a row: their sources are part of every run key.
ROW_CODE = ("studies.task", "validation.metrics")


class Job(Protocol):
    """What the engine runs: one model on one resolved scenario (a studies.design.Run, a cable-way case)."""

    @property
    def index(self) -> int:
        """Position in the study (names its series folder)."""

    @property
    def point(self) -> tuple[tuple[str, Any], ...]:
        """(key, value) of the varied parameters."""

    @property
    def model(self) -> str:
        """Family name (studies.task runs it)."""

    @property
    def scenario(self) -> Any:
        """The resolved scenario (sent to the worker as it is)."""

    @property
    def key(self) -> str:
        """Key of its stored row."""

    @property
    def scenario_hash(self) -> str:
        """Hash of the resolved scenario."""

    @property
    def cost(self) -> float:
        """Relative cost among the jobs of its model (longest first, so the workers finish together)."""

    def short(self) -> Any:
        """Its scenario cut short (a worker's warm-up run)."""


@dataclass(frozen=True)
class Keyed:
    """A job's fields, with its key and scenario hash from ``model`` and ``scenario`` (each computed on first use)."""

    index: int
    """Position of the point in the design."""
    point: tuple[tuple[str, Any], ...]
    """(key, value) of every varied parameter, in the study's order."""
    model: str
    """The family that runs it."""
    scenario: Any
    """The resolved scenario."""

    @cached_property
    def key(self) -> str:
        """Hash of model, resolved scenario and code version (24 hex digits, :func:`run_key`)."""
        return run_key(self.model, self.scenario)

    @cached_property
    def scenario_hash(self) -> str:
        """The resolved scenario's own hash (its ``hash()``)."""
        return str(self.scenario.hash())


@dataclass(frozen=True)
class Run(Keyed):
    """One model run of a study point."""

    scenario: Scenario

    @property
    def cost(self) -> float:
        """Relative cost among the runs of its model (simulated time x model size), for ordering and grouping."""
        s = self.scenario
        if self.model == "mbs":
            return s.simulation.duration * s.mbs.elements / s.mbs.step * 1e-3
        return s.simulation.duration * s.galerkin.modes * 1e-2

    def short(self) -> Scenario:
        """Its scenario cut to a few output steps (a worker's warm-up run)."""
        sim = self.scenario.simulation
        return self.scenario.with_values(**{"simulation.duration": min(sim.duration, 4 * sim.output_step)})


@cache
def row_code_version() -> str:
    """SHA-256 (16 hex) of the sources that compute a row from a result (task, metrics, filters, signals)."""
    digest = hashlib.sha256()
    files = sorted({path for module in ROW_CODE for path in executed_files(module)})
    for path in files:
        digest.update(Path(path).name.encode())
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()[:16]


def run_key(model: str, scenario: Scenario | Cableway, extra: dict[str, Any] | None = None) -> str:
    """The key of a run's stored row: model, resolved scenario, model and row code versions."""
    text = json.dumps(
        {
            "model": model,
            "scenario": scenario.to_dict(),
            "code": model_code_version(model),
            "row_code": row_code_version(),
            "extra": extra or {},
        },
        sort_keys=True,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def data_digest(data: Any) -> str:
    """SHA-256 (16 hex) of plain data in canonical JSON (measured signals in a fit's run keys)."""
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def points(study: Study) -> list[dict[str, Any]]:
    """Every point of a grid (the product, first parameter slowest) or a sample (seeded, scrambled)."""
    if study.kind == "grid":
        keys = [p.key for p in study.parameters]
        return [dict(zip(keys, combo)) for combo in itertools.product(*(p.values for p in study.parameters))]
    if study.kind == "sample":
        return sample_points(study, study.count)
    raise ValueError(f"kind {study.kind!r} has no fixed design")


def sample_points(study: Study, count: int) -> list[dict[str, float]]:
    """``count`` points of a scrambled Sobol or Latin-hypercube design in the parameter bounds (seeded)."""
    from scipy.stats import qmc  # only here: scipy.stats takes seconds to import

    d = len(study.parameters)
    engine = (
        qmc.Sobol(d, scramble=True, seed=study.seed)
        if study.method == "sobol"
        else qmc.LatinHypercube(d, seed=study.seed)
    )
    unit = engine.random(count)
    low = np.array([p.low for p in study.parameters])
    high = np.array([p.high for p in study.parameters])
    values = qmc.scale(unit, low, high)
    return [{p.key: float(v) for p, v in zip(study.parameters, row)} for row in values]


def resolve(study: Study, point: dict[str, Any]) -> Scenario:
    """The scenario of one point: the base with the point's values (and the ringing duration)."""
    try:
        scenario = study.scenario.with_values(**point)
        if study.ringing is not None:
            scenario = with_ringing(scenario, study.ringing)
    except ScenarioError as exc:
        raise ScenarioError(f"study point {_label(point)}: {exc}") from None
    return scenario


def with_ringing(scenario: Scenario, ringing: float) -> Scenario:
    """The scenario lasting until the cabin has left the rope plus ``ringing`` s."""
    cab = scenario.cabin
    if cab.speed <= 0:
        raise ScenarioError("study.ringing: needs cabin.speed > 0")
    duration = (scenario.rope.span - cab.position) / scenario.horizontal_speed + ringing
    step = scenario.simulation.output_step
    return scenario.with_values(**{"simulation.duration": round(np.ceil(duration / step) * step, 9)})


def _label(point: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in point.items())


def runs(study: Study, design: list[dict[str, Any]] | None = None) -> list[Run]:
    """Every run of the design: each point with each study model, plus the check model every k-th point."""
    design = points(study) if design is None else design
    out = []
    for i, point in enumerate(design):
        scenario = resolve(study, point)
        models = list(study.models)
        if study.check_model and study.check_every and i % study.check_every == 0 and study.check_model not in models:
            models.append(study.check_model)
        for model in models:
            out.append(Run(i, tuple(point.items()), model, scenario))
    return out
