"""The report's sections: each plans its runs and builds its content.

A section module has ``plan(ctx) -> list[RunSpec]`` (the runs it needs,
deterministic, so building can look them up again) and ``build(ctx) ->
Section`` (checks, figures with their CSV data, tables, text). A section
reads the runs of its own plan and both models' dynamic runs of the scenario;
one that reads another section's runs names that section in ``READS`` (it may
be built in a process that holds only those, :mod:`validation.building`).
Nothing in a section renders HTML or Markdown; :mod:`validation.report` does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from validation.checks import Check


@dataclass(frozen=True)
class FigureRef:
    """A figure written into the output folder, with the CSV data behind it."""

    png: Path
    """Path relative to the output folder."""
    csv: Path | None
    caption: str
    key: bool = False
    """Shown on the report's first page too (the drawing, the two or three figures read first)."""


@dataclass(frozen=True)
class Table:
    """A table of the report (cells already formatted)."""

    caption: str
    header: list[str]
    rows: list[list[str]]
    key: bool = False
    """Shown on the report's first page too (the peak table)."""


@dataclass
class Section:
    """The content of one report section."""

    key: str
    title: str
    intro: str = ""
    """Markdown text before the figures (paragraphs, lists, **bold**, `code`)."""
    checks: list[Check] = field(default_factory=list)
    figures: list[FigureRef] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    """Highlighted warnings (lift-off, failed runs)."""
    notes: str = ""
    """Markdown text after the tables."""
