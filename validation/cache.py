"""A cache of model runs, keyed by what determines their result.

The key is the SHA-256 of: the model family, the kind of run (static or
dynamic), the resolved scenario (every setting, defaults filled in) and the
code version of that model. The code version is the SHA-256 of the model
package's source files and of the contract modules it imports, plus the
versions of numpy, scipy and exudyn: it changes with every edit that can
change a result, committed or not, and not with edits to the report.
A result is stored as ``<key>.npz`` (arrays) and ``<key>.json`` (scalars,
solver statistics); a run is reused only when both files are there.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from functools import lru_cache
from importlib import metadata, resources
from pathlib import Path
from typing import Any

import numpy as np

from validation.models import MODELS
from validation.results import DynamicResult, StaticResult, _jsonable
from validation.scenario import Scenario

#: Contract modules every model imports; an edit there can change any result.
CONTRACT_MODULES = ("scenario.py", "results.py", "errors.py", "tomlio.py")
VERSIONED = ("numpy", "scipy", "exudyn")

_STATIC_ARRAYS = ("x", "w", "sheave_forces", "sheave_points")
_STATIC_SCALARS = ("model", "rocker_angle", "cabin_x", "cabin_force", "wall_time_s", "solver", "extra")
_DYNAMIC_ARRAYS = ("t", "cabin_x", "cabin_y", "rope_w_at_cabin", "rocker_angle", "sheave_forces", "cabin_force",
                   "probe_x", "probe_w", "map_x", "map_w")


@lru_cache(maxsize=None)
def model_code_version(model: str) -> str:
    """SHA-256 (16 hex digits) of a model's sources, the contract modules and library versions."""
    digest = hashlib.sha256()
    package = resources.files(MODELS[model])
    files = sorted(Path(str(package)).rglob("*.py"))
    files += [Path(str(resources.files("validation") / name)) for name in CONTRACT_MODULES]
    for path in files:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    for name in VERSIONED:
        try:
            digest.update(f"{name}={metadata.version(name)}".encode())
        except metadata.PackageNotFoundError:
            digest.update(f"{name}=none".encode())
    return digest.hexdigest()[:16]


@dataclass(frozen=True)
class RunSpec:
    """One model run: model family, "static" or "dynamic", and the resolved scenario."""

    model: str
    kind: str
    scenario: Scenario

    def key(self) -> str:
        """The cache key (hex)."""
        text = json.dumps({"model": self.model, "kind": self.kind, "scenario": self.scenario.to_dict(),
                           "code": model_code_version(self.model)}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:24]

    @property
    def label(self) -> str:
        """Short name for progress bars and logs."""
        return f"{self.model} {self.kind} {self.scenario.name}"


class RunCache:
    """Results stored in ``folder`` (no caching when ``folder`` is None)."""

    def __init__(self, folder: Path | None):
        self.folder = None if folder is None else Path(folder)

    def load(self, spec: RunSpec) -> StaticResult | DynamicResult | None:
        """The stored result of ``spec``, or None."""
        if self.folder is None:
            return None
        stem = self.folder / spec.key()
        if not (stem.with_suffix(".npz").exists() and stem.with_suffix(".json").exists()):
            return None
        meta = json.loads(stem.with_suffix(".json").read_text())
        with np.load(stem.with_suffix(".npz"), allow_pickle=False) as arrays:
            data = {name: arrays[name] for name in arrays.files}
        return _dynamic_from(data, meta) if spec.kind == "dynamic" else _static_from(data, meta, "")

    def store(self, spec: RunSpec, result: StaticResult | DynamicResult) -> None:
        """Store ``result`` under the key of ``spec`` (atomically, arrays first)."""
        if self.folder is None:
            return
        self.folder.mkdir(parents=True, exist_ok=True)
        stem = self.folder / spec.key()
        arrays, meta = _dynamic_parts(result) if isinstance(result, DynamicResult) else _static_parts(result, "")
        meta["label"] = spec.label
        _atomic(stem.with_suffix(".npz"), lambda f: np.savez(f, **arrays))
        _atomic(stem.with_suffix(".json"), lambda f: f.write(json.dumps(_jsonable(meta)).encode()))


def _atomic(path: Path, write: Any) -> None:
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
    with open(tmp, "wb") as handle:
        write(handle)
    os.replace(tmp, path)


def _static_parts(r: StaticResult, prefix: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    arrays = {prefix + name: np.asarray(getattr(r, name), dtype=float) for name in _STATIC_ARRAYS}
    meta = {prefix + name: getattr(r, name) for name in _STATIC_SCALARS}
    return arrays, meta


def _static_from(data: dict[str, np.ndarray], meta: dict[str, Any], prefix: str) -> StaticResult:
    fields = {name: data[prefix + name] for name in _STATIC_ARRAYS}
    scalars = {name: meta[prefix + name] for name in _STATIC_SCALARS}
    scalars["cabin_x"] = float("nan") if scalars["cabin_x"] is None else scalars["cabin_x"]
    return StaticResult(**fields, **scalars)


def _dynamic_parts(r: DynamicResult) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    arrays, meta = _static_parts(r.static, "static.")
    arrays |= {name: np.asarray(getattr(r, name), dtype=float) for name in _DYNAMIC_ARRAYS}
    arrays |= {f"extra.{name}": np.asarray(values) for name, values in r.extra.items()}
    meta |= {"model": r.model, "wall_time_s": r.wall_time_s, "solver": r.solver, "extra_names": list(r.extra)}
    return arrays, meta


def _dynamic_from(data: dict[str, np.ndarray], meta: dict[str, Any]) -> DynamicResult:
    return DynamicResult(
        model=meta["model"], static=_static_from(data, meta, "static."),
        **{name: data[name] for name in _DYNAMIC_ARRAYS},
        wall_time_s=meta["wall_time_s"], solver=meta["solver"],
        extra={name: data[f"extra.{name}"] for name in meta["extra_names"]},
    )
