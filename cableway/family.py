"""The cable-way cabin's rows of the family table (light: imports no solver code)."""

from ropeway_spec.family import FamilyEntry

ODE = FamilyEntry(name="cableway-ode", system="cableway", module="cableway.ode", order=0)
MBS = FamilyEntry(name="cableway-mbs", system="cableway", module="cableway.mbs", order=1)
