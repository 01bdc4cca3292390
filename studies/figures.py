"""Figures of a study, each written as PNG with the CSV of the data it shows.

One varied parameter: the metrics against it (peak and minimum sheave
forces, dynamic factors, peak rocker angle; lift-off shaded; resonance
speeds marked when the parameter is the cabin speed; the check model's
points as markers) and the bifurcation-style diagram of the ringing maxima.
Two grid parameters: maps of the metrics. Otherwise: each metric against
each parameter as scatter plots.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from studies.resonance import Resonance
from validation.outputs import write_csv
from validation.sections import FigureRef

MAP_METRICS = (
    "dynamic_factor_sheave1",
    "dynamic_factor_sheave2",
    "min_sheave1_force",
    "min_sheave2_force",
    "peak_rocker_angle",
    "peak_w_under_cabin",
)


def table(rows: list[dict[str, Any]], key: str, metric: str) -> tuple[np.ndarray, np.ndarray]:
    """(parameter values, metric values) of ok rows, nan for missing metrics, sorted by the parameter."""
    pairs = [(float(r["point"][key]), _value(r, metric)) for r in rows if r["status"] == "ok"]
    pairs.sort()
    return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])


def _value(row: dict[str, Any], metric: str) -> float:
    value = row.get("metrics", {}).get(metric)
    return np.nan if value is None or isinstance(value, str) else float(value)


def sheaves(rows: list[dict[str, Any]]) -> int:
    """Number of sheaves in the rows' metrics."""
    names = {m for r in rows for m in r.get("metrics", {})}
    return sum(1 for i in range(1, 100) if f"peak_sheave{i}_force" in names)


def save(stage: Path, name: str, fig: Figure, columns: dict[str, np.ndarray], caption: str) -> FigureRef:
    """Write figures/<name>.png and figures/<name>.csv into the stage."""
    folder = stage / "figures"
    folder.mkdir(parents=True, exist_ok=True)
    fig.savefig(folder / f"{name}.png", dpi=110)
    width = max(len(v) for v in columns.values())
    padded = {k: np.concatenate([np.asarray(v, float), np.full(width - len(v), np.nan)]) for k, v in columns.items()}
    write_csv(folder / f"{name}.csv", padded)
    return FigureRef(Path("figures") / f"{name}.png", Path("figures") / f"{name}.csv", caption)


def response(
    stage: Path, key: str, by_model: dict[str, list[dict[str, Any]]], marks: list[Resonance], main: str
) -> FigureRef:
    """Sheave forces, dynamic factors and rocker angle against one parameter, for every model."""
    rows = by_model[main]
    n = sheaves(rows)
    fig = Figure(figsize=(8, 9.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    columns: dict[str, np.ndarray] = {}
    styles: dict[str, dict[str, Any]] = {
        main: {"lw": 1.2},
        **{m: {"ls": "none", "marker": "o", "ms": 4} for m in by_model if m != main},
    }
    for model, model_rows in by_model.items():
        for i in range(1, n + 1):
            for metric, ax, scale, label in (
                (f"peak_sheave{i}_force", axes[0], 1e-3, "peak"),
                (f"min_sheave{i}_force", axes[0], 1e-3, "min"),
                (f"peak_sheave{i}_force_filtered", axes[0], 1e-3, "peak 20 Hz"),
                (f"dynamic_factor_sheave{i}", axes[1], 1.0, ""),
            ):
                x, y = table(model_rows, key, metric)
                columns[f"{model}.{key}"], columns[f"{model}.{metric}"] = x, y
                ax.plot(x, y * scale, label=f"{model} sheave {i} {label}".strip(), **styles[model])
        x, y = table(model_rows, key, "peak_rocker_angle")
        columns[f"{model}.peak_rocker_angle"] = y
        axes[2].plot(x, np.degrees(y), label=model, **styles[model])
    _shade_liftoff(axes, key, rows, n)
    _mark(axes, marks)
    axes[0].set_ylabel("sheave force [kN]")
    axes[1].set_ylabel("dynamic factor (peak 20 Hz / static)")
    axes[2].set_ylabel("peak |rocker angle| [deg]")
    axes[2].set_xlabel(key)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="x-small", ncol=2)
    fig.suptitle(f"Response against {key}")
    caption = (
        f"Peak, minimum and 20 Hz filtered peak sheave forces, dynamic factors and the peak rocker angle "
        f"against {key} ({main}: lines; other models: markers). Grey: a sheave lifts off. Dashed "
        "verticals: resonance speeds (passage time = natural period, labelled mode/passage)."
    )
    return save(stage, "response", fig, columns, caption)


def _shade_liftoff(axes: Any, key: str, rows: list[dict[str, Any]], n: int) -> None:
    x = np.array(sorted(float(r["point"][key]) for r in rows if r["status"] == "ok"))
    if len(x) == 0:
        return
    total = np.zeros(len(x))
    for i in range(1, n + 1):
        total += np.nan_to_num(table(rows, key, f"liftoff_time_sheave{i}")[1])
    half = np.diff(x).min() / 2 if len(x) > 1 else 0.5
    for xv, lifted in zip(x, total):
        if lifted > 0:
            for ax in axes:
                ax.axvspan(xv - half, xv + half, color="0.6", alpha=0.35, lw=0)


def _mark(axes: Any, marks: list[Resonance]) -> None:
    for r in marks:
        for ax in axes:
            ax.axvline(r.speed, color="tab:purple", ls="--", lw=0.7, alpha=0.7)
        axes[0].annotate(
            f"{r.mode}/{r.passage} {r.frequency:.2f} Hz",
            (r.speed, 1.0),
            xycoords=("data", "axes fraction"),
            rotation=90,
            va="top",
            ha="right",
            fontsize=6,
        )


def bifurcation(stage: Path, key: str, rows: list[dict[str, Any]], marks: list[Resonance]) -> FigureRef | None:
    """The local maxima of the rocker angle in the free ringing against the parameter."""
    xs, ys = [], []
    for r in rows:
        text = r.get("metrics", {}).get("rocker_ringing_maxima") if r["status"] == "ok" else ""
        for v in (text or "").split(";"):
            if v:
                xs.append(float(r["point"][key]))
                ys.append(float(v))
    if not xs:
        return None
    fig = Figure(figsize=(8, 4), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(xs, np.degrees(ys), ".", color="k", ms=2, ls="none")
    _mark([ax], marks)
    ax.set_xlabel(key)
    ax.set_ylabel("local maxima of rocker angle [deg]")
    ax.set_title("Ringing after the cabin has left the rope")
    ax.grid(True, alpha=0.3)
    caption = (
        f"Bifurcation-style diagram: every local maximum of the rocker angle after the cabin has left the "
        f"rope (free ringing, at most the last 40 per run) against {key}. One point per value: a single "
        "decaying mode reads as a fan of points; scattered clouds would be irregular motion."
    )
    return save(stage, "bifurcation", fig, {key: np.array(xs), "rocker_maximum_rad": np.array(ys)}, caption)


def maps(
    stage: Path,
    keys: tuple[str, str],
    values: tuple[tuple[float, ...], tuple[float, ...]],
    rows: list[dict[str, Any]],
    model: str,
) -> FigureRef:
    """Maps of the metrics over a two-parameter grid (one model)."""
    metrics = [m for m in MAP_METRICS if any(m in r.get("metrics", {}) for r in rows)]
    xa, xb = np.array(values[0], float), np.array(values[1], float)
    cols = 2
    fig = Figure(figsize=(8, 2.8 * ((len(metrics) + 1) // cols)), layout="constrained")
    axes = np.atleast_1d(fig.subplots((len(metrics) + 1) // cols, cols)).ravel()
    columns: dict[str, np.ndarray] = {keys[0]: np.repeat(xa, len(xb)), keys[1]: np.tile(xb, len(xa))}
    lookup = {(float(r["point"][keys[0]]), float(r["point"][keys[1]])): r for r in rows}
    for ax, metric in zip(axes, metrics):
        grid = np.array(
            [
                [
                    _value(lookup[(a, b)], metric) if (a, b) in lookup and lookup[(a, b)]["status"] == "ok" else np.nan
                    for a in xa
                ]
                for b in xb
            ]
        )
        columns[metric] = grid.T.ravel()
        mesh = ax.pcolormesh(xa, xb, grid, shading="nearest", cmap="viridis")
        fig.colorbar(mesh, ax=ax)
        ax.set_title(metric, fontsize=9)
        ax.set_xlabel(keys[0], fontsize=8)
        ax.set_ylabel(keys[1], fontsize=8)
        if xb.min() > 0 and xb.max() / xb.min() > 20:
            ax.set_yscale("log")
        if xa.min() > 0 and xa.max() / xa.min() > 20:
            ax.set_xscale("log")
    for ax in axes[len(metrics) :]:
        ax.set_visible(False)
    caption = f"Metrics of the {model} runs over the grid {keys[0]} x {keys[1]} (white: failed runs)."
    return save(stage, f"maps-{model}", fig, columns, caption)


def scatter(stage: Path, keys: list[str], rows: list[dict[str, Any]], model: str) -> FigureRef:
    """The largest dynamic factor and the peak rocker angle against each parameter (samples)."""
    n = sheaves(rows)
    fig = Figure(figsize=(8, 2.6 * len(keys)), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(keys), 2))
    columns: dict[str, np.ndarray] = {}
    ok = [r for r in rows if r["status"] == "ok"]
    factor = np.array(
        [max((_value(r, f"dynamic_factor_sheave{i}") for i in range(1, n + 1)), default=np.nan) for r in ok]
    )
    angle = np.array([_value(r, "peak_rocker_angle") for r in ok])
    columns["max_dynamic_factor"], columns["peak_rocker_angle"] = factor, angle
    for row_axes, key in zip(axes, keys):
        x = np.array([float(r["point"][key]) for r in ok])
        columns[key] = x
        row_axes[0].plot(x, factor, ".", ms=3)
        row_axes[1].plot(x, np.degrees(angle), ".", ms=3)
        row_axes[0].set_ylabel("max dynamic factor")
        row_axes[1].set_ylabel("peak rocker angle [deg]")
        for ax in row_axes:
            ax.set_xlabel(key)
            ax.grid(True, alpha=0.3)
    caption = f"The largest dynamic factor over the sheaves and the peak rocker angle of every {model} sample."
    return save(stage, f"samples-{model}", fig, columns, caption)
