"""Section 8: the cable-way cabin, when its validation module is present."""

from __future__ import annotations

import importlib
from pathlib import Path

from validation.sections import FigureRef, Section
from validation.sections.context import Context

KEY = "cableway"
MODULE = "validation.cableway_validate"


def available() -> bool:
    """True when the cable-way validation module is installed."""
    try:
        importlib.import_module(MODULE)
    except ModuleNotFoundError as exc:
        if exc.name != MODULE:
            raise
        return False
    return True


def build(ctx: Context) -> Section:
    """Run the cable-way comparison and wrap its result as a report section."""
    if not available():
        return Section(KEY, "8 Cable-way cabin", intro="The cable-way validation module is not present; skipped.")
    result = importlib.import_module(MODULE).cableway_section(ctx.out_dir, ctx.quick)
    text = _attr(result, ("markdown", "text", "markdown_text"), "")
    figures = [_figure(ctx.out_dir, p) for p in _attr(result, ("figures", "figure_paths"), [])]
    figures = [f for f in figures if f.png.as_posix() not in text]  # the text shows the others in place
    return Section(KEY, f"8 {_attr(result, ('title',), 'Cable-way cabin')}", intro=text,
                   checks=list(_attr(result, ("checks",), [])), figures=figures)


def _attr(obj: object, names: tuple[str, ...], default: object) -> object:
    return next((getattr(obj, n) for n in names if hasattr(obj, n)), default)


def _figure(out_dir: Path, path: object) -> FigureRef:
    if isinstance(path, FigureRef):
        return path
    p, root = Path(str(path)), out_dir.resolve()
    rel = p.relative_to(root) if p.is_absolute() and p.is_relative_to(root) else p
    csv = rel.with_suffix(".csv")
    full_csv = csv if csv.is_absolute() else out_dir / csv
    return FigureRef(rel, csv if full_csv.exists() else None, p.stem.replace("_", " "))
