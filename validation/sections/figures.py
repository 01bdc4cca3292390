"""Comparison figures: both formulations on one axis, their difference below.

Every figure is written as PNG with the CSV of exactly the data it shows.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from validation.outputs import write_csv
from validation.sections import FigureRef

COLORS = {"galerkin": "tab:blue", "mbs": "tab:orange"}
DPI = 100


def save(folder: Path, name: str, fig: Figure, columns: dict[str, np.ndarray], caption: str) -> FigureRef:
    """Write ``<name>.png`` and ``<name>.csv`` into ``folder``; paths relative to its parent."""
    folder.mkdir(parents=True, exist_ok=True)
    fig.savefig(folder / f"{name}.png", dpi=DPI)
    write_csv(folder / f"{name}.csv", columns)
    rel = Path(folder.name)
    return FigureRef(rel / f"{name}.png", rel / f"{name}.csv", caption)


def overlay(
    x: np.ndarray,
    curves: dict[str, np.ndarray],
    ylabel: str,
    title: str,
    xlabel: str = "t [s]",
    raw: dict[str, np.ndarray] | None = None,
    scale: float = 1.0,
    unchecked_from: float | None = None,
) -> Figure:
    """Two (or more) curves on one axis; the difference of the first two below.

    ``raw`` curves (e.g. unfiltered forces) are drawn thin and light behind;
    every value is multiplied by ``scale`` for display (e.g. 1e-3 for kN);
    from ``unchecked_from`` on (an x value) the axes are shaded grey.
    """
    fig = Figure(figsize=(8, 4.2), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=[3, 1.3])
    for name, values in (raw or {}).items():
        top.plot(x, values * scale, lw=0.5, alpha=0.35, color=_color(name), label=f"{name} (raw)")
    for i, (name, values) in enumerate(curves.items()):
        top.plot(x, values * scale, lw=1.3, ls="-" if i == 0 else "--", color=_color(name), label=name)
    names = list(curves)
    if len(names) >= 2:
        bottom.plot(x, (curves[names[0]] - curves[names[1]]) * scale, color="k", lw=0.9)
        bottom.set_ylabel(f"{_short(names[0])} - {_short(names[1])}", fontsize="small")
    if unchecked_from is not None and unchecked_from < x[-1]:
        for ax in (top, bottom):
            ax.axvspan(unchecked_from, x[-1], color="grey", alpha=0.12, lw=0)
    top.set_ylabel(ylabel)
    top.set_title(title, fontsize="medium")
    top.legend(loc="best", fontsize="small")
    bottom.set_xlabel(xlabel)
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    return fig


def maps(x: np.ndarray, t: np.ndarray, fields: dict[str, np.ndarray], cabin_x: np.ndarray) -> Figure:
    """Space-time maps of w(x, t) side by side, and their difference."""
    names = list(fields)
    fig = Figure(figsize=(10, 3.8), layout="constrained")
    axes = fig.subplots(1, len(names) + 1, sharey=True)
    limit = max(float(np.max(np.abs(f))) for f in fields.values())
    for ax, name in zip(axes, names):
        mesh = ax.pcolormesh(x, t, fields[name], shading="auto", cmap="RdBu_r", vmin=-limit, vmax=limit)
        ax.set_title(name, fontsize="medium")
    fig.colorbar(mesh, ax=axes[len(names) - 1], label="w [m]")
    diff = fields[names[0]] - fields[names[1]]
    dlim = max(float(np.percentile(np.abs(diff), 99.5)), 1e-12)  # a few ringing samples must not wash it out
    mesh = axes[-1].pcolormesh(x, t, diff, shading="auto", cmap="PuOr", vmin=-dlim, vmax=dlim)
    axes[-1].set_title(f"{names[0]} - {names[1]}", fontsize="medium")
    fig.colorbar(mesh, ax=axes[-1], label="difference [m] (scale: 99.5th percentile)", extend="both")
    for ax in axes:
        ax.plot(cabin_x, t, color="k", lw=0.6, ls=":")
        ax.set_xlabel("x [m]")
    axes[0].set_ylabel("t [s]")
    return fig


def _color(name: str) -> str | None:
    return next((c for key, c in COLORS.items() if name.startswith(key)), None)


def _short(name: str) -> str:
    return name.split(" ")[0]
