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
from typing import Any

import numpy as np

from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import Scenario
from studies.spec import Study
from validation.cache import executed_files, model_code_version

#: The modules that turn a result into a row: their sources are part of every run key.
ROW_CODE = ("studies.task", "validation.metrics")


@dataclass(frozen=True)
class Run:
    """One model run of a study point."""

    index: int
    """Position of the point in the design."""
    point: tuple[tuple[str, Any], ...]
    """(key, value) of every varied parameter, in the study's order."""
    model: str
    scenario: Scenario

    @cached_property
    def key(self) -> str:
        """Hash of model, resolved scenario and code version (24 hex digits; computed on first use)."""
        return run_key(self.model, self.scenario)


@cache
def row_code_version() -> str:
    """SHA-256 (16 hex) of the sources that compute a row from a result (task, metrics, filters, signals)."""
    digest = hashlib.sha256()
    files = sorted({path for module in ROW_CODE for path in executed_files(module)})
    for path in files:
        digest.update(Path(path).name.encode())
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()[:16]


def run_key(model: str, scenario: Scenario, extra: dict[str, Any] | None = None) -> str:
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
    duration = (scenario.rope.span - cab.position) / cab.speed + ringing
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
