"""Quasi-static stand-ins for the two model families, for testing the validation
machinery without solving dynamics: each output sample is the exact static
string with the cabin at its position (unilateral supports), optionally scaled.
They follow the result contract; they are not models of the physics."""

from __future__ import annotations

import math

import numpy as np

from validation import exact
from ropeway_spec.results import DynamicResult, StaticResult, map_grid, output_times, static_grid


def _supports(s):
    sup = s.support
    if sup.type == "none":
        return []
    if sup.type == "rocker":
        top = sup.pivot[1] + sup.axle_height + sup.sheave_radius
        return [(sup.pivot[0] - sup.half_spacing, top, sup.contact_stiffness),
                (sup.pivot[0] + sup.half_spacing, top, sup.contact_stiffness)]
    return [(x, y, sup.contact_stiffness) for x, y in zip(sup.sheave_x, sup.sheave_top)]


def _solve(s, x, cabin_x):
    """Exact static string with unilateral spring supports, w on x and all sheave forces."""
    rope, g = s.rope, s.simulation.gravity
    loads = [] if s.cabin.load == "none" or cabin_x >= rope.span else [(cabin_x, s.cabin.mass * g)]
    springs = _supports(s)
    active = list(range(len(springs)))
    while True:
        w, f = exact.string_static(x, rope.span, rope.tension, rope.mass_per_length, g,
                                   [springs[i] for i in active], loads)
        if np.all(f >= 0):
            break
        active.pop(int(np.argmin(f)))
    forces = np.zeros(len(springs))
    forces[active] = f
    return w, forces


def solve_static(s, scale=1.0, name="fake"):
    pts = [p[0] for p in _supports(s)] + ([s.cabin.position] if s.cabin.load != "none" else [])
    x = static_grid(s, pts)
    w, f = _solve(s, x, s.cabin.position)
    points = np.array([[p[0], p[1]] for p in _supports(s)]).reshape(-1, 2)
    cabin = math.nan if s.cabin.load == "none" else s.cabin.position
    return StaticResult(name, x, scale * w, 0.0, scale * f, points, cabin,
                        0.0 if s.cabin.load == "none" else s.cabin.mass * s.simulation.gravity, 0.001)


def _green(x, xi, span, tension):
    """Unit-force string deflection, broadcast over x (last axis) and xi (first axis), m/N."""
    x, xi = np.asarray(x)[None, :], np.asarray(xi)[:, None]
    return np.where(x <= xi, x * (span - xi), xi * (span - x)) / (tension * span)


def _solve_all(s, x, cabin_x):
    """_solve for every cabin position at once (falls back per sample where a sheave lifts off)."""
    rope, g = s.rope, s.simulation.gravity
    springs = _supports(s)
    on = (cabin_x < rope.span) & (s.cabin.load != "none")
    load = s.cabin.mass * g * on
    sw = exact.self_weight(x, rope.span, rope.tension, rope.mass_per_length, g)
    w = sw[None, :] - load[:, None] * _green(x, cabin_x, rope.span, rope.tension)
    forces = np.zeros((len(cabin_x), len(springs)))
    if springs:
        xs = np.array([p[0] for p in springs])
        ys = np.array([p[1] for p in springs])
        free_s = exact.self_weight(xs, rope.span, rope.tension, rope.mass_per_length, g)[None, :] \
            - load[:, None] * _green(xs, cabin_x, rope.span, rope.tension)
        matrix = _green(xs, xs, rope.span, rope.tension).T + np.diag([1.0 / p[2] for p in springs])
        forces = np.linalg.solve(matrix, (ys[None, :] - free_s).T).T
        w = w + forces @ _green(x, xs, rope.span, rope.tension)
        for k in np.flatnonzero(np.any(forces < 0, axis=1)):
            w[k], forces[k] = _solve(s, x, cabin_x[k])
    return w, forces


def simulate(s, progress=None, scale=1.0, name="fake"):
    static = solve_static(s, scale, name)
    t = output_times(s)
    cabin_x = np.minimum(s.cabin.position + s.cabin.speed * t, s.rope.span)
    mx = map_grid(s)
    probes = np.asarray(s.output.probes, dtype=float)
    w, forces = _solve_all(s, np.concatenate([mx, probes]), cabin_x)
    w_cab = np.array([np.interp(xc, mx, row[:len(mx)]) for xc, row in zip(cabin_x, w)])
    map_w, probe_w = w[:, :len(mx)], w[:, len(mx):]
    if progress:
        progress(t[-1])
    cab_f = np.where(cabin_x < s.rope.span, s.cabin.mass * s.simulation.gravity, 0.0)
    return DynamicResult(name, static, t, cabin_x, scale * w_cab, scale * w_cab, np.zeros(len(t)), scale * forces,
                         cab_f, probes, scale * probe_w, mx, scale * map_w, 0.01, {"solver": "quasi-static fake"})
