"""Hand-built results for the metric tests: a known deflection and copies of it."""

from __future__ import annotations

import math

import numpy as np

from ropeway_spec.results import DynamicResult, StaticResult

SPAN = 100.0


def static(scale: float = 1.0, forces=(4000.0, 4000.0), angle: float = 1e-3, x=None, model="a") -> StaticResult:
    """A half-sine sag of 0.5 m (times ``scale``) with two sheave forces."""
    x = np.linspace(0.0, SPAN, 1001) if x is None else np.asarray(x, dtype=float)
    w = -0.5 * scale * np.sin(math.pi * x / SPAN)
    points = np.array([[50.0, 0.0], [60.0, 0.0]])
    return StaticResult(model, x, w, angle * scale, np.asarray(forces, dtype=float) * scale, points, 25.0, 3924.0, 0.0)


def dynamic(scale: float = 1.0, nt: int = 501, dt: float = 0.01, model="a", force=None) -> DynamicResult:
    """A travelling sine deflection, a rocker swing and two sheave forces, each times ``scale``."""
    t = np.arange(nt) * dt
    x_map = np.linspace(0.0, SPAN, 21)
    cabin_x = 20.0 * t
    w_cab = -0.4 * scale * np.sin(math.pi * t / t[-1])
    probes = np.array([25.0, 75.0])
    probe_w = -0.3 * scale * np.sin(np.outer(t, [1.0, 2.0]))
    phi = 0.01 * scale * np.sin(2 * math.pi * 0.5 * t)
    forces = np.column_stack([4000 + 1000 * np.sin(2 * math.pi * t), 4000 - 1000 * np.sin(2 * math.pi * t)]) * scale
    if force is not None:
        forces = force
    map_w = -0.4 * scale * np.outer(np.sin(math.pi * t / t[-1]), np.sin(math.pi * x_map / SPAN))
    return DynamicResult(
        model,
        static(scale, model=model),
        t,
        cabin_x,
        w_cab,
        w_cab,
        phi,
        forces,
        np.full(nt, 3924.0),
        probes,
        probe_w,
        x_map,
        map_w,
        0.0,
    )
