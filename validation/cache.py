"""A cache of model runs, keyed by what determines their result.

The key is the SHA-256 of: the model family, the kind of run (static or
dynamic), the resolved scenario (every setting, defaults filled in) and the
code version of that model. The code version is the SHA-256 of the source
files a run executes (the family's module and the project modules it
imports, transitively), plus the versions of numpy, scipy, exudyn and numba:
it changes with every edit that can change a result, committed or not, and
not with edits to the report or to another formulation.
A result is stored as ``<key>.npz`` (arrays) and ``<key>.json`` (scalars,
solver statistics); a run is reused only when both files are there.
"""

from __future__ import annotations

import ast
import dataclasses
import hashlib
import importlib.util
import json
import os
from dataclasses import dataclass
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from ropeway_spec.family import family, table
from ropeway_spec.results import DynamicResult, StaticResult, _jsonable
from ropeway_spec.scenario import Scenario

VERSIONED = ("numpy", "scipy", "exudyn", "numba")


@lru_cache(maxsize=None)
def model_code_version(model: str) -> str:
    """SHA-256 (16 hex digits) of the code a run of ``model`` executes, and library versions.

    The code is the family's module and every project module it imports,
    followed through the imports (so the contract is in, the comparison code
    and the other formulations are out).
    """
    digest = hashlib.sha256()
    for path in executed_files(family(model).module):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    for name in VERSIONED:
        try:
            digest.update(f"{name}={metadata.version(name)}".encode())
        except metadata.PackageNotFoundError:
            digest.update(f"{name}=none".encode())
    return digest.hexdigest()[:16]


def executed_files(module: str) -> list[Path]:
    """The source files of ``module`` and of the project modules it imports, transitively, sorted."""
    project = {module.split(".")[0], "ropeway_spec"} | {e.module.split(".")[0] for e in table().values()}
    seen: dict[str, Path] = {}
    todo = [module]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        try:
            spec = importlib.util.find_spec(name)
        except (ModuleNotFoundError, ValueError):  # "from module import name": a name, not a module
            spec = None
        if spec is None or spec.origin is None or not spec.origin.endswith(".py"):
            continue
        seen[name] = Path(spec.origin)
        is_package = spec.submodule_search_locations is not None
        todo += [m for m in _imported(seen[name], name, is_package) if m.split(".")[0] in project]
    return sorted(seen.values())


def _imported(path: Path, name: str, is_package: bool) -> list[str]:
    """Modules named by the import statements of one file, with their parent packages."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            found.append(node.module)
            found += [f"{node.module}.{alias.name}" for alias in node.names]  # "from package import module"
    parents = [".".join(m.split(".")[:i]) for m in found for i in range(1, m.count(".") + 1)]
    return found + parents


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


def _field_names(cls: type, kind: str) -> tuple[str, ...]:
    """Field names of a result class holding arrays ("arrays") or plain data ("scalars")."""
    hints = {f.name: str(f.type) for f in dataclasses.fields(cls)}
    arrays = tuple(name for name, hint in hints.items() if "ndarray" in hint and "dict" not in hint)
    if kind == "arrays":
        return arrays
    return tuple(n for n, hint in hints.items() if n not in arrays and hint != "StaticResult")


_STATIC_ARRAYS = _field_names(StaticResult, "arrays")
_STATIC_SCALARS = _field_names(StaticResult, "scalars")
_DYNAMIC_ARRAYS = _field_names(DynamicResult, "arrays")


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
