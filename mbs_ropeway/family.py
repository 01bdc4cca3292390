"""This formulation's row of the family table (light: imports no Exudyn)."""

from mbs_ropeway.settings import INTEGRATORS, MbsSettings, check, estimate, run_check
from ropeway_spec.family import FamilyEntry

FAMILY = FamilyEntry(
    name="mbs",
    system="ropeway",
    module="mbs_ropeway.model",
    order=1,
    settings=MbsSettings,
    check=check,
    solvers=INTEGRATORS,
    run_check=run_check,
    estimate=estimate,
)
