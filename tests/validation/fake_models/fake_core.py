"""Stand-ins for the two model families with known solutions and known, injected errors, for testing the
validation machinery in seconds. They follow the result contract; they are not models of the physics.

- Statics: the exact constant-tension string on unilateral spring supports (the sheaves at their tops,
  the contact stiffness), a rocker turned to the root of its moment balance about the pivot
  (validation.exact.rocker_moment) with the sheave tops rotated.
- Dynamics on a supported rope: quasi-static, each output sample the static solution with the cabin at its
  position (the rocker balanced at every sample).
- Dynamics on a bare string: the moving weight's modal response from the static start (frequencies with EI;
  the quasi-static string part in closed form, the dynamic part over DYNAMIC_MODES modes) and, after the
  weight has left, each mode's free vibration decaying at c / (2 mu).
- Discretisation: every deflection, angle and force is the exact one times 1 + sum C h^p over the family's
  resolutions (DISCRETISATION: L/modes for galerkin; L/elements and the step for mbs), so a convergence
  study sees the order p and its Richardson estimate the exact value.
- Injected differences (``inject``): a uniform scale, a time shift (the signals lag by ``time_shift`` s), a
  local bump on one probe's deflection, a sheave top moved down (``sheave_drop``: lift-off moves).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from collections.abc import Iterator

import numpy as np
from scipy.optimize import brentq

from ropeway_spec.results import DynamicResult, StaticResult, map_grid, output_times, static_grid
from validation import exact

#: Discretisation error per family: (scenario table, setting, C, p) with h = L / N for counts, the step for
#: the step. At the --quick settings the report tests run (32 modes; 50 elements, 2e-3 s) the terms are
#: 1.6e-3, 8e-4 and 8e-4: inside every tolerance with room for the bare-string response's own 2e-3 (the
#: 0.5 % moving-force checks), so the baseline passes; and far above rounding, so the orders are observable.
DISCRETISATION = {
    "galerkin": (("galerkin", "modes", 1.6e-4, 2.0),),
    "mbs": (("mbs", "elements", 4.0e-4, 1.0), ("mbs", "step", 200.0, 2.0)),
}

#: Modes of the dynamic part of the bare-string response (its tail falls like 1 / n^3; the EI part of the
#: quasi-static amplitudes, 4e-4 of the deflection in all, is complete only near n = L sqrt(S/EI) / pi).
DYNAMIC_MODES = 1000

NO_INJECTION = {"scale": 1.0, "time_shift": 0.0, "bump": None, "sheave_drop": None}


@contextlib.contextmanager
def stand_in_families() -> Iterator[None]:
    """Both ropeway families replaced by these stand-ins, without injected errors; restored on exit. The
    static section's exact modelling difference (validation.metrics.static_model_gap: the frictionless rope
    of the real multibody cable against the constant-S string) is off: both stand-ins are one exact model."""
    import mbs_fake

    from ropeway_spec.family import table
    from validation import metrics
    from validation.cache import model_code_version

    saved, injected = {name: table()[name] for name in ("galerkin", "mbs")}, dict(mbs_fake.INJECT)
    gap = metrics.static_model_gap
    mbs_fake.INJECT.update(NO_INJECTION)
    for name, entry in saved.items():
        table()[name] = dataclasses.replace(entry, module=f"{name}_fake")
    metrics.static_model_gap = no_gap
    model_code_version.cache_clear()  # run keys name the family's code: the stand-ins' now, as in a worker
    try:
        yield
    finally:
        table().update(saved)
        mbs_fake.INJECT.update(injected)
        metrics.static_model_gap = gap
        model_code_version.cache_clear()


def no_gap(scenario) -> None:
    """validation.metrics.static_model_gap for the stand-ins: no modelling difference between them."""
    return None


def discretisation_factor(s, family: str) -> float:
    """1 + sum C h^p of the family at the scenario's settings."""
    total = 0.0
    for table, key, c, p in DISCRETISATION.get(family, ()):
        value = getattr(getattr(s, table), key)
        h = value if key == "step" else s.rope.span / value
        total += c * h**p
    return 1.0 + total


# --- statics -------------------------------------------------------------------------------------------


def _tops(s, angle: float, inject) -> np.ndarray:
    """Sheave tops (x, y), (n, 2): the rocker's rotated by ``angle`` about its pivot."""
    sup = s.support
    if sup.type == "none":
        return np.zeros((0, 2))
    if sup.type == "rocker":
        height = sup.axle_height + sup.sheave_radius
        c, sn = math.cos(angle), math.sin(angle)
        tops = np.array(
            [
                [sup.pivot[0] + dx * c - height * sn, sup.pivot[1] + dx * sn + height * c]
                for dx in (-sup.half_spacing, sup.half_spacing)
            ]
        )
    else:
        tops = np.array([[x, y] for x, y in zip(sup.sheave_x, sup.sheave_top)], dtype=float)
    if inject["sheave_drop"] is not None:
        index, drop = inject["sheave_drop"]
        tops[index, 1] -= drop
    return tops


def _string(s, x, tops, cabin_x, load):
    """Exact string on unilateral springs at ``tops`` (active set): w on x and the sheave forces."""
    rope, g, k = s.rope, s.simulation.gravity, s.support.contact_stiffness
    loads = [(cabin_x, load)] if load > 0 and cabin_x < rope.span else []
    active = list(range(len(tops)))
    while True:
        springs = [(tops[i, 0], tops[i, 1], k) for i in active]
        w, f = exact.inclined_string_static(
            x, rope.span, rope.right_height, rope.tension, rope.mass_per_length, g, springs, loads
        )
        if np.all(f >= 0):
            break
        active.pop(int(np.argmin(f)))
    forces = np.zeros(len(tops))
    forces[active] = f
    return w, forces


def _moment(s, forces, tops, angle):
    sup = s.support
    return exact.rocker_moment(
        forces, tops, sup.pivot, angle, sup.axle_height, sup.body_mass + 2 * sup.sheave_mass, s.simulation.gravity
    )


def equilibrium(s, x, cabin_x: float, load: float, inject=NO_INJECTION):
    """(w on x, sheave forces, rocker angle, sheave tops) of the exact string, the rocker balanced."""
    angle = 0.0
    if s.support.type == "rocker":

        def moment(a):
            tops = _tops(s, a, inject)
            return _moment(s, _string(s, tops[:, 0], tops, cabin_x, load)[1], tops, a)

        angle = brentq(moment, -0.2, 0.2, xtol=1e-15)
    tops = _tops(s, angle, inject)
    w, forces = _string(s, x, tops, cabin_x, load)
    return w, forces, angle, tops


def _cabin_weight(s) -> float:
    return 0.0 if s.cabin.load == "none" else s.cabin.mass * s.simulation.gravity


def solve_static(s, family: str, inject=NO_INJECTION) -> StaticResult:
    scale = inject["scale"] * discretisation_factor(s, family)
    tops = _tops(s, 0.0, inject)
    pts = list(tops[:, 0]) + ([s.cabin.position] if s.cabin.load != "none" else [])
    x = static_grid(s, pts)
    w, f, angle, tops = equilibrium(s, x, s.cabin.position, _cabin_weight(s), inject)
    chord = s.rope.chord_slope * x  # the discretisation scales the deflection about the chord
    w = chord + scale * (w - chord)
    cabin = math.nan if s.cabin.load == "none" else s.cabin.position
    return StaticResult(
        family,
        x,
        w,
        scale * angle,
        scale * f,
        tops,
        cabin,
        _cabin_weight(s),
        0.001,
        right_height=s.rope.right_height,
    )


# --- dynamics ------------------------------------------------------------------------------------------


def _green(x, xi, span, tension):
    """Unit-force string deflection, (len(xi), len(x)), m/N."""
    x, xi = np.asarray(x, dtype=float)[None, :], np.asarray(xi, dtype=float)[:, None]
    return np.where(x <= xi, x * (span - xi), xi * (span - x)) / (tension * span)


def _quasi_static(s, x, cabin_x, inject):
    """w (nt, nx), sheave forces (nt, r), rocker angle (nt,) with the cabin at each cabin_x."""
    rope, g = s.rope, s.simulation.gravity
    load = _cabin_weight(s) * (cabin_x < rope.span)
    nt = len(cabin_x)
    sw = exact.self_weight(x, rope.span, rope.tension, rope.mass_per_length, g)
    w = sw[None, :] - load[:, None] * _green(x, cabin_x, rope.span, rope.tension)
    r = len(_tops(s, 0.0, inject))
    forces, angles = np.zeros((nt, r)), np.zeros(nt)
    if r == 0:
        return w, forces, angles

    sup, k_c = s.support, s.support.contact_stiffness
    weight = (sup.body_mass + 2 * sup.sheave_mass) * g * sup.axle_height if sup.type == "rocker" else 0.0

    def pair_green(a, b):
        """G(a, b) elementwise, m/N."""
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        return lo * (rope.span - hi) / (rope.tension * rope.span)

    def linear(angle):
        """The unilateral solution, each sample at its angle: forces (nt, r), tops (nt, r, 2); vectorised,
        with the active set of the scalar solution (the most negative force dropped until none is left)."""
        if sup.type == "rocker":
            height = sup.axle_height + sup.sheave_radius
            c, sn = np.cos(angle)[:, None], np.sin(angle)[:, None]
            dx = np.array([-sup.half_spacing, sup.half_spacing])[None, :]
            tops = np.stack([sup.pivot[0] + dx * c - height * sn, sup.pivot[1] + dx * sn + height * c], axis=-1)
            if inject["sheave_drop"] is not None:
                tops[:, inject["sheave_drop"][0], 1] -= inject["sheave_drop"][1]
        else:
            tops = np.broadcast_to(_tops(s, 0.0, inject), (nt, r, 2))
        xs, ys = tops[..., 0], tops[..., 1]
        free = exact.self_weight(xs, rope.span, rope.tension, rope.mass_per_length, g) - load[:, None] * pair_green(
            xs, cabin_x[:, None]
        )
        matrix = pair_green(xs[:, :, None], xs[:, None, :]) + np.eye(r)[None] / k_c
        active = np.ones((nt, r), dtype=bool)
        for _ in range(r + 1):
            reduced = (
                np.where(active[:, :, None] & active[:, None, :], matrix, 0.0) + (~active)[:, :, None] * np.eye(r)[None]
            )  # a lifted sheave's row: F_i = 0
            f = np.linalg.solve(reduced, np.where(active, ys - free, 0.0)[..., None])[..., 0]
            bad = np.flatnonzero(np.any(active & (f < 0), axis=1))
            if not len(bad):
                break
            active[bad, np.argmin(np.where(active, f, np.inf), axis=1)[bad]] = False
        return f, tops

    def moments(angle):
        f, tops = linear(angle)
        return -np.sum((tops[..., 0] - sup.pivot[0]) * f, axis=1) + weight * np.sin(angle)

    if sup.type == "rocker":  # secant on every sample at once (the moment is nearly linear in the angle)
        a0, a1 = np.zeros(nt), np.full(nt, 1e-3)
        m0 = moments(a0)
        for _ in range(30):
            m1 = moments(a1)
            moved = m1 != m0
            step = np.where(moved, m1 * (a1 - a0) / np.where(moved, m1 - m0, 1.0), 0.0)
            a0, m0, a1 = a1, m1, a1 - step
            if np.max(np.abs(step)) < 1e-15:
                break
        angles = a1
    forces, tops = linear(angles)
    w = w + np.einsum("kj,kjx->kx", forces, pair_green(np.asarray(x)[None, None, :], tops[..., 0, None]))
    unbalanced = (
        np.abs(moments(angles)) > 1e-9 * max(1.0, float(np.max(np.abs(forces))))
        if sup.type == "rocker"
        else np.zeros(nt, dtype=bool)
    )
    for k in np.flatnonzero(unbalanced):  # the secant did not settle (a kink of the moment): the scalar root
        w[k], forces[k], angles[k], _ = equilibrium(s, x, cabin_x[k], load[k], inject)
    return w, forces, angles


def _under_cabin(s, cabin_x, forces, angles, inject):
    """w under the cabin of the quasi-static solution (exact at the kink, not interpolated), m."""
    rope, g = s.rope, s.simulation.gravity
    load = _cabin_weight(s) * (cabin_x < rope.span)
    w = exact.self_weight(cabin_x, rope.span, rope.tension, rope.mass_per_length, g) - load * cabin_x * (
        rope.span - cabin_x
    ) / (rope.tension * rope.span)
    for k in range(len(cabin_x)):
        tops = _tops(s, angles[k], inject)
        w[k] += forces[k] @ _green([cabin_x[k]], tops[:, 0], rope.span, rope.tension)[:, 0] if len(tops) else 0.0
    return w


def _bare_string(s, x, t):
    """Deflection of a bare string under the moving weight from its static start, and after it left, on x
    (nt, nx) and under the weight (nt,), m."""
    rope, g = s.rope, s.simulation.gravity
    span, tension, mu = rope.span, rope.tension, rope.mass_per_length
    force, v, x0 = _cabin_weight(s), s.cabin.speed, s.cabin.position
    c = math.sqrt(tension / mu)
    t_exit = (span - x0) / v
    on = t <= t_exit
    cabin_x = np.minimum(x0 + v * t, span)
    # the quasi-static string part of every mode in closed form (zero once the weight has left)
    w = exact.self_weight(x, span, tension, mu, g)[None, :] - (force / (1 - (v / c) ** 2)) * on[:, None] * _green(
        x, cabin_x, span, tension
    )
    n = np.arange(1, DYNAMIC_MODES + 1, dtype=float)
    k = n * math.pi / span
    omega = k * np.sqrt((tension + rope.bending_stiffness * k**2) / mu)
    big = k * v
    f = -2.0 * force / (mu * span)
    b = f / (omega**2 - big**2)  # the particular (quasi-static) amplitude with EI
    b_string = f / ((k * c) ** 2 - big**2)
    # T = b sin(k x0 + W t) + a cos(w t) + d sin(w t) from the static start T(0) = f sin(k x0) / w^2, T'(0) = 0
    a = f * np.sin(k * x0) / omega**2 - b * np.sin(k * x0)
    d = -b * big * np.cos(k * x0) / omega
    tt = np.minimum(t, t_exit)[:, None]
    dynamic = (b - b_string) * np.sin(k * x0 + big * tt) + a * np.cos(omega * tt) + d * np.sin(omega * tt)
    # after the exit: free vibration from the state at t_exit, decaying at c / (2 mu)
    te = t_exit
    q_e = b * np.sin(k * x0 + big * te) + a * np.cos(omega * te) + d * np.sin(omega * te)
    v_e = b * big * np.cos(k * x0 + big * te) - a * omega * np.sin(omega * te) + d * omega * np.cos(omega * te)
    rate = rope.damping / (2.0 * mu)
    tau = np.maximum(t - te, 0.0)[:, None]
    free = np.exp(-rate * tau) * (q_e * np.cos(omega * tau) + v_e / omega * np.sin(omega * tau))
    amplitudes = np.where(on[:, None], dynamic, free)
    under = (
        exact.self_weight(cabin_x, span, tension, mu, g)
        - (force / (1 - (v / c) ** 2)) * on * cabin_x * (span - cabin_x) / (tension * span)
        + np.sum(amplitudes * np.sin(np.outer(cabin_x, k)), axis=1)
    )
    return w + amplitudes @ np.sin(np.outer(k, x)), np.where(on, under, 0.0)


def _moving_mass(s, t, w_cab, cab_f):
    """The inertial mass entering a bare string: the exact solution until the first reflection returns
    (validation.exact, as the report's section 4 checks it); the quasi-static weight response after it."""
    rope, cab = s.rope, s.cabin
    keep = (t > 0) & (t <= exact.first_reflection_time(rope.span, rope.tension, rope.mass_per_length, cab.speed))
    w, force = exact.moving_mass_under_load(
        t[keep], rope.span, rope.tension, rope.mass_per_length, cab.mass, cab.speed, s.simulation.gravity
    )
    w_cab, cab_f = np.array(w_cab, dtype=float), np.array(cab_f, dtype=float)
    w_cab[keep], cab_f[keep] = w, force
    return w_cab, cab_f


def simulate(s, family: str, progress=None, inject=NO_INJECTION) -> DynamicResult:
    static = solve_static(s, family, inject)
    scale = inject["scale"] * discretisation_factor(s, family)
    t = output_times(s)
    lag = np.maximum(t - inject["time_shift"], 0.0)
    cabin_x = np.minimum(s.cabin.position + s.cabin.speed * t, s.rope.span)
    mx = map_grid(s)
    probes = np.asarray(s.output.probes, dtype=float)
    grid = np.concatenate([mx, probes])
    lag_x = np.minimum(s.cabin.position + s.cabin.speed * lag, s.rope.span)
    if s.support.type == "none" and s.cabin.load != "none":
        w, w_cab = _bare_string(s, grid, lag)
        forces, angles = np.zeros((len(t), 0)), np.zeros(len(t))
    else:
        w, forces, angles = _quasi_static(s, grid, lag_x, inject)
        w_cab = _under_cabin(s, lag_x, forces, angles, inject)
    map_w, probe_w = w[:, : len(mx)], w[:, len(mx) :]
    if inject["bump"] is not None:
        index, amplitude, t0, width = inject["bump"]
        probe_w[:, index] += amplitude * np.exp(-(((t - t0) / width) ** 2))
    on = cabin_x < s.rope.span
    w_cab = np.where(on, w_cab, 0.0)
    if progress:
        progress(t[-1])
    cab_f = np.where(on, _cabin_weight(s), 0.0)
    if s.support.type == "none" and s.cabin.load == "mass" and s.cabin.position == 0.0:
        w_cab, cab_f = _moving_mass(s, t, w_cab, cab_f)
        cab_f = scale * cab_f  # the injected error reaches the mass's force as it does the deflections
    return DynamicResult(
        family,
        static,
        t,
        cabin_x,
        scale * w_cab,
        scale * w_cab,
        scale * angles,
        scale * forces,
        cab_f,
        probes,
        scale * probe_w,
        mx,
        scale * map_w,
        0.01,
        {"solver": "fake"},
    )
