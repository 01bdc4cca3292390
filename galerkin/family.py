"""This formulation's row of the family table (light: imports no solver code)."""

from galerkin.settings import SOLVERS, GalerkinSettings, check, estimate, run_check
from ropeway_spec.family import FamilyEntry

FAMILY = FamilyEntry(
    name="galerkin",
    system="ropeway",
    module="galerkin.model",
    order=0,
    settings=GalerkinSettings,
    check=check,
    solvers=SOLVERS,
    estimate=estimate,
    run_check=run_check,
)
