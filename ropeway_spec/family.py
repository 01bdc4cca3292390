"""The model families: what a formulation offers, and the table that lists them.

A family is a package with two entry points (:class:`ModelFamily`) and, for
the rope, its own settings table in a scenario (``[galerkin]``, ``[mbs]``),
which it defines and validates itself. Families are listed once, as entry
points of the group :data:`ENTRY_POINT_GROUP` in ``pyproject.toml``; each
points at a :class:`FamilyEntry`. A new formulation adds a package and one
row there and edits nothing here.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from importlib import metadata
from typing import Any, Protocol

from ropeway_spec.limits import Estimate, size_problems

ENTRY_POINT_GROUP = "ropeway_xcheck.families"
#: The systems a family can model: the rope over the tower, the cable-way cabin.
SYSTEMS = ("ropeway", "cableway")


class ModelFamily(Protocol):
    """The two entry points of a formulation (a module satisfies it)."""

    def solve_static(self, scenario: Any) -> Any:
        """The static equilibrium of ``scenario`` (a ``StaticResult`` for the rope)."""

    def simulate(self, scenario: Any, progress: Callable[[float], None] | None = None) -> Any:
        """A run from the static equilibrium (a ``DynamicResult`` for the rope)."""


@dataclass(frozen=True)
class FamilyEntry:
    """One row of the family table."""

    name: str
    """Command and result name ("galerkin", "mbs", "cableway-ode", ...)."""
    system: str
    """Which system it models, one of SYSTEMS."""
    module: str
    """Import path of the module that implements :class:`ModelFamily`."""
    order: int = 0
    """Position among the families of its system (cross-checks read "value, reference" in this order)."""
    settings: type | None = None
    """The family's settings dataclass (its scenario table), or None."""
    table: str = ""
    """Name of that table in a scenario (default: ``name``)."""
    check: Callable[[Any, Any], list[str]] | None = None
    """``check(settings, scenario) -> problems`` naming dotted keys of the table:
    the table's own ranges, checked whenever a scenario is loaded."""
    run_check: Callable[[Any, Any], list[str]] | None = None
    """``run_check(settings, scenario) -> problems``: rules that tie the table to
    the rest of the scenario and matter only when this family runs (the
    multibody step must divide the output step); another family's run never
    sees them. Applied by :meth:`run_problems`."""
    estimate: Callable[[Any, Any, str], list[Estimate]] | None = None
    """``estimate(settings, scenario, kind) -> [Estimate]``: the size of a
    "static" or "dynamic" run, held against :data:`ropeway_spec.limits.LIMITS`."""
    solvers: tuple[str, ...] = ()
    """The names its solver setting accepts (the keys of the family's own integrator table)."""

    @property
    def table_name(self) -> str:
        """The scenario table the family owns."""
        return self.table or self.name

    def run_problems(self, scenario: Any, kind: str = "dynamic", allow_large: bool = False) -> list[str]:
        """Why this family cannot run ``scenario`` ("static" or "dynamic"): run rules, then sizes."""
        settings = getattr(scenario, self.table_name) if self.settings is not None else None
        problems = list(self.run_check(settings, scenario)) if self.run_check is not None else []
        if self.estimate is not None and not problems:
            problems += size_problems(self.name, self.estimate(settings, scenario, kind), allow_large)
        return problems

    def load(self) -> ModelFamily:
        """The module implementing the entry points (imported now)."""
        module: ModelFamily = importlib.import_module(self.module)
        return module


@cache
def table() -> dict[str, FamilyEntry]:
    """Every installed family by name, ordered by system and order.

    This is the one cached table: tests replace an entry in it
    (``monkeypatch.setitem(table(), "galerkin", ...)``) to run stand-in models.
    """
    entries = {}
    for point in metadata.entry_points(group=ENTRY_POINT_GROUP):
        entry = point.load()
        if not isinstance(entry, FamilyEntry) or entry.name != point.name:
            raise TypeError(f"entry point {point.name} = {point.value} is not the FamilyEntry named {point.name!r}")
        entries[point.name] = entry
    return dict(sorted(entries.items(), key=lambda item: (item[1].system, item[1].order, item[0])))


def families(system: str = "ropeway") -> dict[str, FamilyEntry]:
    """The families of one system by name, in their order."""
    return {name: entry for name, entry in table().items() if entry.system == system}


def family(name: str) -> FamilyEntry:
    """One family by name; a KeyError names the installed ones."""
    entries = table()
    if name not in entries:
        raise KeyError(f"no model family {name!r}; installed: {', '.join(entries)}")
    return entries[name]
