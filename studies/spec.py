"""The study file: ``[study]`` with its scenario, models, kind and parameters.

Loaded once and checked completely before anything runs: an unknown key, a
parameter key the scenario does not have, an empty range or a value the
scenario refuses is a :class:`ropeway_spec.errors.ScenarioError` naming the
key (exit 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from ropeway_spec.errors import ScenarioError
from ropeway_spec.scenario import Scenario, load_scenario
from ropeway_spec.tomlio import read_toml

KINDS = ("grid", "sample", "optimise", "fit")
MODELS = ("galerkin", "mbs")
STUDY_KEYS = {
    "name",
    "scenario",
    "models",
    "kind",
    "count",
    "method",
    "seed",
    "ringing",
    "set",
    "parameter",
    "check",
    "optimise",
    "fit",
    "title",
}
PARAMETER_KEYS = {"key", "values", "start", "stop", "count", "low", "high", "initial", "scale"}
CHECK_KEYS = {"model", "every"}
OPTIMISE_KEYS = {"speeds", "popsize", "maxiter", "seed", "tol", "liftoff_penalty", "sweep"}
FIT_KEYS = {"measured", "signals", "diff_step", "max_nfev"}


@dataclass(frozen=True)
class Parameter:
    """One varied scenario key: its values (grid) or its bounds (sample, optimise, fit)."""

    key: str
    values: tuple[float, ...] = ()
    low: float = math.nan
    high: float = math.nan
    initial: float = math.nan
    """fit: the starting value (default: the scenario's)."""


@dataclass(frozen=True)
class Study:
    """A resolved study (every key checked)."""

    name: str
    title: str
    scenario: Scenario
    """The base scenario with ``[study.set]`` applied."""
    scenario_source: str
    models: tuple[str, ...]
    kind: str
    parameters: tuple[Parameter, ...]
    fixed: dict[str, Any] = field(default_factory=dict)
    count: int = 0
    method: str = "sobol"
    seed: int = 0
    ringing: float | None = None
    """s: when set, each run lasts (L - cabin.position)/cabin.speed + ringing."""
    check_model: str | None = None
    check_every: int = 0
    optimise: dict[str, Any] = field(default_factory=dict)
    fit: dict[str, Any] = field(default_factory=dict)
    source: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The study as resolved, for study.json."""
        return {
            "name": self.name,
            "title": self.title,
            "scenario": self.scenario_source,
            "models": list(self.models),
            "kind": self.kind,
            "set": self.fixed,
            "count": self.count,
            "method": self.method,
            "seed": self.seed,
            "ringing": self.ringing,
            "check": {"model": self.check_model, "every": self.check_every},
            "parameters": [
                {
                    "key": p.key,
                    "values": list(p.values),
                    "low": _num(p.low),
                    "high": _num(p.high),
                    "initial": _num(p.initial),
                }
                for p in self.parameters
            ],
            "optimise": self.optimise,
            "fit": self.fit,
            "source": self.source,
            "base_scenario": self.scenario.to_dict(),
        }


def _num(value: float) -> float | None:
    return None if math.isnan(value) else value


def builtin_names() -> list[str]:
    """Names of the built-in studies."""
    folder = resources.files("studies") / "builtin"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def locate(source: str) -> tuple[Path, str]:
    """The file and name of a built-in study or a study file."""
    if source in builtin_names():
        return Path(str(resources.files("studies") / "builtin" / f"{source}.toml")), source
    path = Path(source)
    if not path.exists():
        raise ScenarioError(f"study {source!r} is neither a built-in ({', '.join(builtin_names())}) nor a file")
    return path, path.stem


def load_study(source: str) -> Study:
    """Read and check a study by built-in name or TOML path."""
    path, name = locate(source)
    data = read_toml(path)
    unknown = sorted(set(data) - {"study"})
    if unknown:
        raise ScenarioError(f"{unknown[0]}: unknown table in the study (only [study])")
    table = data.get("study")
    if not isinstance(table, dict):
        raise ScenarioError("study: the file has no [study] table")
    _unknown(table, STUDY_KEYS, "study")
    return _build(table, name, path)


def _unknown(table: dict[str, Any], allowed: set[str], prefix: str) -> None:
    for key in table:
        if key not in allowed:
            raise ScenarioError(f"{prefix}.{key}: unknown key")


def _build(t: dict[str, Any], name: str, path: Path) -> Study:
    kind = _choice(t.get("kind", "grid"), KINDS, "study.kind")
    models = t.get("models", ["galerkin"])
    if not isinstance(models, list) or not models:
        raise ScenarioError("study.models: expected a non-empty array of galerkin, mbs")
    for m in models:
        _choice(m, MODELS, "study.models")
    fixed = t.get("set", {})
    if not isinstance(fixed, dict):
        raise ScenarioError("study.set: expected a table of dotted keys")
    scenario_source = _scenario_source(t.get("scenario", "reference"), path)
    base = _base_scenario(scenario_source, fixed)
    params = tuple(_parameter(p, i, kind, base) for i, p in enumerate(_list(t.get("parameter", []))))
    if not params and kind != "fit":
        raise ScenarioError("study.parameter: a study needs at least one [[study.parameter]]")
    keys = [p.key for p in params]
    if len(set(keys)) != len(keys):
        raise ScenarioError("study.parameter: a key appears twice")
    check = t.get("check", {})
    _unknown(check, CHECK_KEYS, "study.check")
    study = Study(
        name=str(t.get("name", name)),
        title=str(t.get("title", f"Study {t.get('name', name)}")),
        scenario=base,
        scenario_source=scenario_source,
        models=tuple(models),
        kind=kind,
        parameters=params,
        fixed=dict(fixed),
        count=_count(t, kind),
        method=_method(t),
        seed=_int(t.get("seed", 0), "study.seed"),
        ringing=_ringing(t.get("ringing")),
        check_model=_check_model(check),
        check_every=_int(check.get("every", 0), "study.check.every"),
        optimise=_section(t, "optimise", OPTIMISE_KEYS, kind),
        fit=_section(t, "fit", FIT_KEYS, kind),
        source=str(path),
    )
    if kind == "fit" and "measured" not in study.fit:
        raise ScenarioError('study.fit.measured: required for kind = "fit" (a CSV file)')
    return study


def _choice(value: Any, options: tuple[str, ...], key: str) -> str:
    if value not in options:
        raise ScenarioError(f"{key}: must be one of {', '.join(options)}; got {value!r}")
    return value


def _list(value: Any) -> list[dict[str, Any]]:
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise ScenarioError("study.parameter: expected [[study.parameter]] tables")
    return value


def _int(value: Any, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ScenarioError(f"{key}: expected a non-negative integer, got {value!r}")
    return value


def _count(t: dict[str, Any], kind: str) -> int:
    if kind != "sample":
        if "count" in t:
            raise ScenarioError(f'study.count: only used by kind = "sample", not {kind!r}')
        return 0
    count = _int(t.get("count", 0), "study.count")
    if count < 1:
        raise ScenarioError("study.count: a sample needs count >= 1")
    return count


def _method(t: dict[str, Any]) -> str:
    return _choice(t.get("method", "sobol"), ("sobol", "lhs"), "study.method")


def _ringing(value: Any) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
        raise ScenarioError(f"study.ringing: expected a time >= 0 in s, got {value!r}")
    return float(value)


def _check_model(check: dict[str, Any]) -> str | None:
    return None if "model" not in check else _choice(check["model"], MODELS, "study.check.model")


def _section(t: dict[str, Any], name: str, allowed: set[str], kind: str) -> dict[str, Any]:
    table = t.get(name, {})
    if not isinstance(table, dict):
        raise ScenarioError(f"study.{name}: expected a table")
    if table and kind != name:
        raise ScenarioError(f"study.{name}: only used by kind = {name!r}, not {kind!r}")
    _unknown(table, allowed, f"study.{name}")
    return dict(table)


def _scenario_source(value: Any, path: Path) -> str:
    if not isinstance(value, str):
        raise ScenarioError(f"study.scenario: expected a built-in name or a file, got {value!r}")
    relative = path.parent / value
    return str(relative) if value.endswith(".toml") and relative.exists() else value


def _base_scenario(source: str, fixed: dict[str, Any]) -> Scenario:
    scenario = load_scenario(source)
    for key in fixed:
        require_key(scenario, key, "study.set")
    try:
        return scenario.with_values(**fixed)
    except ScenarioError as exc:
        raise ScenarioError(f"study.set: {exc}") from None


def require_key(scenario: Scenario, key: Any, where: str) -> None:
    """Raise unless ``key`` names a setting of the scenario (a dotted key such as ``cabin.speed``)."""
    node: Any = scenario.to_dict()
    parts = str(key).split(".") if isinstance(key, str) else []
    for part in parts:
        if not isinstance(node, dict) or part not in node:
            raise ScenarioError(f"{where}: {key!r} is not a key of scenario {scenario.name!r}")
        node = node[part]
    if not parts or isinstance(node, dict):
        raise ScenarioError(f"{where}: {key!r} is not a key of scenario {scenario.name!r}")


def _parameter(p: dict[str, Any], i: int, kind: str, base: Scenario) -> Parameter:
    where = f"study.parameter[{i}]"
    _unknown(p, PARAMETER_KEYS, where)
    if "key" not in p:
        raise ScenarioError(f"{where}.key: required")
    require_key(base, p["key"], f"{where}.key")
    where = f"study.parameter[{i}] ({p['key']})"
    if kind == "grid":
        values = _grid_values(p, where)
        return Parameter(p["key"], values=values)
    low, high = (_number(p.get(k), f"{where}.{k}") for k in ("low", "high"))
    if not low < high:
        raise ScenarioError(f"{where}: empty range, low {low} must be below high {high}")
    initial = _number(p["initial"], f"{where}.initial") if "initial" in p else math.nan
    return Parameter(p["key"], low=low, high=high, initial=initial)


def _number(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ScenarioError(f"{key}: expected a finite number, got {value!r}")
    return float(value)


def _grid_values(p: dict[str, Any], where: str) -> tuple[Any, ...]:
    if "values" in p:
        values = p["values"]
        if not isinstance(values, list) or not values:
            raise ScenarioError(f"{where}.values: empty range (expected a non-empty array)")
        return tuple(values)
    if not {"start", "stop", "count"} <= set(p):
        raise ScenarioError(f"{where}: give values = [...] or start, stop and count")
    start, stop = _number(p["start"], f"{where}.start"), _number(p["stop"], f"{where}.stop")
    count = p["count"]
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ScenarioError(f"{where}.count: empty range (expected an integer >= 1, got {count!r})")
    if count > 1 and start == stop:
        raise ScenarioError(f"{where}: empty range (start = stop = {start} with count {count})")
    step = (stop - start) / (count - 1) if count > 1 else 0.0
    return tuple(float(start + k * step) for k in range(count))
