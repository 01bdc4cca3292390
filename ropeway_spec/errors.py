"""Exceptions that the command line maps to exit codes.

``ScenarioError`` (exit 2) is bad input: a malformed or out-of-range scenario,
or a scenario the physics cannot hold (a rocker with no stable equilibrium).
``SolverError`` (exit 1) is a solver that did not converge or blew up; its
message carries the solver's own words. Neither ever comes with a result.
``OutputError`` (exit 1) is a step that writes an output and failed (the
PDF printer); the output folder is then left as it was.
"""


class ScenarioError(ValueError):
    """The scenario is invalid; the message names the key and the problem."""


class SolverError(RuntimeError):
    """A solver failed; the message carries the solver's own message."""


class OutputError(RuntimeError):
    """Writing an output failed; the message names the file and the cause."""
