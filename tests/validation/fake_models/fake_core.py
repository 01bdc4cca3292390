"""Quasi-static stand-ins for the two model families, for testing the validation
machinery without solving dynamics: each output sample is the exact static
string with the cabin at its position (unilateral supports), optionally scaled.
They follow the result contract; they are not models of the physics."""

from __future__ import annotations

import math

import numpy as np

from validation import exact
from validation.results import DynamicResult, StaticResult, map_grid, output_times, static_grid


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


def simulate(s, progress=None, scale=1.0, name="fake"):
    static = solve_static(s, scale, name)
    t = output_times(s)
    cabin_x = np.minimum(s.cabin.position + s.cabin.speed * t, s.rope.span)
    mx = map_grid(s)
    probes = np.asarray(s.output.probes, dtype=float)
    n = len(_supports(s))
    w_cab, forces, probe_w, map_w = np.zeros(len(t)), np.zeros((len(t), n)), np.zeros((len(t), len(probes))), np.zeros((len(t), len(mx)))
    for k, xc in enumerate(cabin_x):
        pts = np.concatenate([mx, probes, [xc]])
        w, f = _solve(s, pts, xc)
        map_w[k], probe_w[k], w_cab[k], forces[k] = w[:len(mx)], w[len(mx):-1], w[-1], f
        if progress:
            progress(t[k])
    cab_f = np.where(cabin_x < s.rope.span, s.cabin.mass * s.simulation.gravity, 0.0)
    return DynamicResult(name, static, t, cabin_x, scale * w_cab, scale * w_cab, np.zeros(len(t)), scale * forces,
                         cab_f, probes, scale * probe_w, mx, scale * map_w, 0.01, {"solver": "quasi-static fake"})
