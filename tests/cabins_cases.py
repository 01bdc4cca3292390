"""Several-cabin scenarios shared by the cabin tests of both formulations and the exact reference."""

from __future__ import annotations

from collections.abc import Sequence

from ropeway_spec.scenario import Scenario, from_dict, load_scenario

#: The two cabins of the bare-string cases: (load, mass kg, position m, speed m/s); the first leaves at 2 s.
CABINS = (("force", 400.0, 60.0, 20.0), ("force", 300.0, 30.0, 20.0))


def _table(load: str, mass: float, position: float, speed: float) -> dict:
    return {"load": load, "mass": mass, "position": position, "speed": speed}


def bare_cabins(cabins: Sequence[tuple] = CABINS, extra: Sequence[str] = ()) -> Scenario:
    """The built-in bare string (no support, counterweight) with the cabins ``cabins`` (one table: one cabin,
    none: load "none"), and the overrides ``extra``."""
    data = load_scenario("bare-string", list(extra)).to_dict()
    tables = [_table(*c) for c in cabins]
    data["cabin"] = tables[0] if len(tables) == 1 else tables if tables else {"load": "none"}
    return from_dict(data, source="bare cabins")
