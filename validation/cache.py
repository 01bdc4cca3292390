"""A cache of model runs, keyed by what determines their result.

The key is the SHA-256 of: the model family, the kind of run (static or
dynamic), the resolved scenario (every setting, defaults filled in) and the
code version of that model. The code version is the SHA-256 of the source
files a run executes (the family's module and the project modules it
imports, transitively), plus the versions of numpy, scipy, exudyn and numba:
it changes with every edit that can change a result, committed or not, and
not with edits to the report or to another formulation.
A result is stored as ``<key>.npz`` (arrays) and ``<key>.json`` (scalars,
solver statistics, and the entry's seal: the key it was stored under and the
SHA-256 of the arrays file and of the scalars). A run is reused only when both
files are there and the seal verifies; an entry that fails to load or to
verify is reported once (its file named), deleted and recomputed. A cache
folder that cannot be written is reported when the cache is opened and the
validation then runs without a cache.
"""

from __future__ import annotations

import ast
import contextlib
import dataclasses
import hashlib
import importlib.util
import io
import json
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from ropeway_spec.family import family, table
from ropeway_spec.results import DynamicResult, StaticResult, _jsonable
from ropeway_spec.scenario import Scenario

VERSIONED = ("numpy", "scipy", "exudyn", "numba")


@cache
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


def own_tables(model: str, data: dict[str, Any]) -> dict[str, Any]:
    """The resolved scenario ``data`` without the other families' settings tables: a model never reads them
    (the formulations are independent), so a change to [mbs] keeps the Galerkin runs and the other way round.
    A reused run's provenance then shows the other tables as they were when it ran."""
    own = family(model).table_name
    others = {entry.table_name for entry in table().values()} - {own}
    return {key: value for key, value in data.items() if key not in others}


@dataclass(frozen=True)
class RunSpec:
    """One model run: model family, "static" or "dynamic", and the resolved scenario."""

    model: str
    kind: str
    scenario: Scenario

    def key(self) -> str:
        """The cache key (hex)."""
        # the name is a label, not physics: a byte-identical copy of a built-in reuses its runs
        text = json.dumps(
            {
                "model": self.model,
                "kind": self.kind,
                "scenario": own_tables(self.model, self.scenario.to_dict(with_name=False)),
                "code": model_code_version(self.model),
            },
            sort_keys=True,
        )
        return hashlib.sha256(text.encode()).hexdigest()[:24]

    @property
    def label(self) -> str:
        """Short name for progress bars and logs."""
        return f"{self.model} {self.kind} {self.scenario.name}"


class CacheEntryError(ValueError):
    """A stored entry does not verify against its seal."""


def _stderr_warning(message: str) -> None:
    print(f"warning: {message}", file=sys.stderr, flush=True)


class RunCache:
    """Results stored in ``folder`` (no caching when ``folder`` is None).

    ``warn`` receives every problem as one sentence naming the file (default:
    printed to stderr); ``notes`` keeps them for the report.
    """

    def __init__(self, folder: Path | None, warn: Callable[[str], None] = _stderr_warning):
        self.warn = warn
        self.notes: list[str] = []
        self._reported: set[str] = set()
        self.folder = None if folder is None else self._writable(Path(folder))

    def _writable(self, folder: Path) -> Path | None:
        """``folder`` if a file can be written there now, else None (reported)."""
        probe = folder / f".probe-{os.getpid()}.tmp"
        try:
            folder.mkdir(parents=True, exist_ok=True)
            probe.write_bytes(b"")
            probe.unlink()
        except OSError as exc:
            self._note(f"cache folder {folder} cannot be written ({exc.strerror or exc}): running without a cache")
            return None
        return folder

    def _note(self, message: str) -> None:
        self.notes.append(message)
        self.warn(message)

    def load(self, spec: RunSpec) -> StaticResult | DynamicResult | None:
        """The stored result of ``spec``, or None (also for an entry that fails to load or verify)."""
        if self.folder is None:
            return None
        key = spec.key()
        stem = self.folder / key
        if not (stem.with_suffix(".npz").exists() and stem.with_suffix(".json").exists()):
            return None
        try:
            data, meta = _read_entry(stem, key)
            return _dynamic_from(data, meta) if spec.kind == "dynamic" else _static_from(data, meta, "")
        except Exception as exc:  # any fault of a stored file: the cache is only a cache
            self._discard(stem, exc)
            return None

    def _discard(self, stem: Path, exc: Exception) -> None:
        """Report an unusable entry once, naming its file, and delete it."""
        if stem.name not in self._reported:
            self._reported.add(stem.name)
            reason = str(exc) if isinstance(exc, CacheEntryError) else f"{type(exc).__name__}: {exc}"
            self._note(
                f"cache entry {stem}.npz/.json is unusable ({reason.splitlines()[0] if reason else ''}): "
                "deleted, the run is recomputed"
            )
        for suffix in (".npz", ".json"):
            with contextlib.suppress(OSError):
                stem.with_suffix(suffix).unlink()

    def store(self, spec: RunSpec, result: StaticResult | DynamicResult) -> None:
        """Store ``result`` under the key of ``spec`` (atomically, arrays first, sealed)."""
        if self.folder is None:
            return
        key = spec.key()
        stem = self.folder / key
        arrays, meta = _dynamic_parts(result) if isinstance(result, DynamicResult) else _static_parts(result, "")
        meta["label"] = spec.label
        buffer = io.BytesIO()
        np.savez(buffer, **arrays)  # type: ignore[arg-type]
        blob = buffer.getvalue()
        meta = _jsonable(meta)
        meta["entry"] = {"key": key, "arrays_sha256": _sha(blob), "meta_sha256": _sha(_canonical(meta))}
        try:
            _atomic(stem.with_suffix(".npz"), blob)
            _atomic(stem.with_suffix(".json"), json.dumps(meta).encode())
        except OSError as exc:
            self._note(
                f"cache folder {self.folder} cannot be written ({exc.strerror or exc}): "
                "running without a cache from now on"
            )
            self.folder = None


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _canonical(meta: dict[str, Any]) -> bytes:
    return json.dumps({k: v for k, v in meta.items() if k != "entry"}, sort_keys=True).encode()


def _read_entry(stem: Path, key: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Arrays and scalars of an entry whose seal verifies; CacheEntryError otherwise."""
    meta = json.loads(stem.with_suffix(".json").read_bytes().decode("utf-8"))
    seal = meta.get("entry") if isinstance(meta, dict) else None
    if not isinstance(seal, dict):
        raise CacheEntryError("no seal: written by an older version or not a cache entry")
    if seal.get("key") != key:
        raise CacheEntryError(f"stored under key {seal.get('key')!r}, not {key!r}")
    if seal.get("meta_sha256") != _sha(_canonical(meta)):
        raise CacheEntryError("the scalars do not match their checksum")
    blob = stem.with_suffix(".npz").read_bytes()
    if seal.get("arrays_sha256") != _sha(blob):
        raise CacheEntryError("the arrays do not match their checksum")
    with np.load(io.BytesIO(blob), allow_pickle=False) as arrays:
        data = {name: arrays[name] for name in arrays.files}
    return data, meta


def _atomic(path: Path, blob: bytes) -> None:
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
    try:
        tmp.write_bytes(blob)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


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
    fields: dict[str, Any] = {name: data[prefix + name] for name in _STATIC_ARRAYS}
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
        model=meta["model"],
        static=_static_from(data, meta, "static."),
        **{name: data[name] for name in _DYNAMIC_ARRAYS},
        wall_time_s=meta["wall_time_s"],
        solver=meta["solver"],
        extra={name: data[f"extra.{name}"] for name in meta["extra_names"]},
    )
