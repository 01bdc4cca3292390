"""Formulation 2: the rope as Exudyn ANCF cable elements (see mbs_ropeway.model)."""
