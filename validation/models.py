"""The table of model families, looked up by name (the only place that names them)."""

from __future__ import annotations

import importlib
from types import ModuleType

#: Command name -> package exposing ``solve_static`` and ``simulate``.
MODELS = {"galerkin": "galerkin", "mbs": "mbs_ropeway"}


def model(name: str) -> ModuleType:
    """The package of a model family by its command name."""
    return importlib.import_module(MODELS[name])
