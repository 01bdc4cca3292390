"""Scenario format, result format, cross-checks and the ``ropeway`` command line.

The models (``galerkin``, ``mbs_ropeway``) import only ``validation.scenario``,
``validation.results`` and ``validation.errors`` from here: the shared data
contract, never the comparison code.
"""
