"""Figures of one run. Each function takes a result (and optional axes) and
returns the figure; nothing here shows a window or holds global state."""

from __future__ import annotations

from pathlib import Path
from typing import cast

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ropeway_spec.results import DynamicResult, StaticResult, probe_column
from ropeway_spec.scenario import Scenario


def _axes(ax: Axes | None, size: tuple[float, float] = (8, 4)) -> tuple[Figure, Axes]:
    if ax is not None:
        # Axes.figure is Figure | SubFigure; the axes passed here are drawn on a Figure of their own
        return cast(Figure, ax.figure), ax
    fig = Figure(figsize=size, layout="constrained")
    return fig, fig.add_subplot()


def plot_static(static: StaticResult, ax: Axes | None = None, label: str | None = None) -> Figure:
    """Static deflection line with the sheave contact points."""
    fig, ax = _axes(ax)
    ax.plot(static.x, static.w, label=label or static.model)
    points = np.asarray(static.sheave_points).reshape(-1, 2)
    if len(points):
        ax.plot(points[:, 0], points[:, 1], "v", color="k", label="sheave contact")
    for k, x in enumerate(static.cabins_x if len(static.cabins_x) else [static.cabin_x]):
        if np.isfinite(x):
            ax.axvline(x, color="tab:red", lw=0.8, ls="--", label="cabin" if k == 0 else None)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("w [m]")
    ax.set_title(f"Static deflection, max sag {static.max_sag:.4f} m")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return fig


def plot_timeseries(result: DynamicResult, with_rocker: bool) -> Figure:
    """Deflection under the cabin and at the probes, rocker angle, sheave forces."""
    rows = 3 if with_rocker else 2
    fig = Figure(figsize=(8, 2.6 * rows), layout="constrained")
    axes = fig.subplots(rows, 1, sharex=True)
    for k in range(result.cabin_count):
        tag = "" if result.cabin_count == 1 else f" {k + 1}"
        axes[0].plot(result.t, result.cabin_track(k)["rope_w_at_cabin"], label=f"under cabin{tag}")
    for i, x in enumerate(result.probe_x):
        axes[0].plot(result.t, result.probe_w[:, i], label=probe_column(float(x)))
    axes[0].set_ylabel("w [m]")
    axes[0].legend(loc="best", fontsize="small")
    force_ax = axes[-1]
    for i in range(result.sheave_forces.shape[1]):
        force_ax.plot(result.t, result.sheave_forces[:, i] / 1e3, label=f"sheave {i + 1}")
    force_ax.set_ylabel("contact force [kN]")
    if result.sheave_forces.shape[1]:
        force_ax.legend(loc="best", fontsize="small")
    if with_rocker:
        axes[1].plot(result.t, np.degrees(result.rocker_angle))
        axes[1].set_ylabel("rocker angle [deg]")
    force_ax.set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"Time histories ({result.model})")
    return fig


def plot_map(result: DynamicResult, ax: Axes | None = None) -> Figure:
    """Space-time map of the rope deflection w(x, t)."""
    fig, ax = _axes(ax, (8, 4.5))
    mesh = ax.pcolormesh(result.map_x, result.t, result.map_w, shading="auto", cmap="viridis")
    for k in range(result.cabin_count):
        ax.plot(
            result.cabin_track(k)["cabin_x"], result.t, color="w", lw=0.8, ls="--", label="cabin" if k == 0 else None
        )
    fig.colorbar(mesh, ax=ax, label="w [m]")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("t [s]")
    ax.set_title(f"Rope deflection over space and time ({result.model})")
    return fig


def save_run_figures(folder: Path, scenario: Scenario, static: StaticResult, dynamic: DynamicResult | None) -> None:
    """Write the figures of one run as PNG files into ``folder``."""
    plot_static(static).savefig(folder / "static.png", dpi=110)
    if dynamic is None:
        return
    plot_timeseries(dynamic, with_rocker=scenario.beam_count >= 1).savefig(folder / "timeseries.png", dpi=110)
    plot_map(dynamic).savefig(folder / "deflection_map.png", dpi=110)
