"""Formulation 1: the rope as Galerkin sine modes (see galerkin.model)."""
