"""Section 6: solver cross-checks (the seed's ode45 / ode15s study), both formulations."""

from __future__ import annotations

from typing import Any

from ropeway_spec.family import family
from validation import metrics, tolerances
from validation.cache import RunSpec
from validation.compare import common_dynamic
from validation.sections import Section, Table
from validation.sections.context import Context
from validation.sections.figures import overlay, save

KEY = "solvers"
#: Strict tolerances of the "default against strict" comparisons.
STRICT = {"galerkin": {"galerkin.rtol": 1.0e-8, "galerkin.atol": 1.0e-11}, "mbs": {"mbs.newton_rtol": 1.0e-8}}
EXPLICIT = ("RK45", "DOP853", "LSODA")
SCIPY = ("RK45", "DOP853", "Radau", "BDF", "LSODA")
#: Tolerance of each kind of comparison (reasons in validation/tolerances.py).
GATES: dict[str, float | dict[str, float]] = {"solver": tolerances.SOLVER_REL, "scheme": tolerances.SCHEME_TOLERANCE}


#: Spectral radius of the second generalized-alpha run (the first is the scenario's).
OTHER_RHO = 0.8


def comparisons(ctx: Context) -> list[tuple[str, str, dict[str, Any], dict[str, Any], str]]:
    """(model, label, overrides A, overrides B, gate) of every cross-check.

    gate: "solver" (same discrete equations, SOLVER_REL), "scheme" (two
    second-order integrators at one step: their difference is the
    time-discretisation error, SCHEME_TOLERANCE) or "info" (shown, not checked).
    """
    g = ctx.scenario.galerkin
    scipy_method = g.solver if g.solver in SCIPY else "RK45"
    explicit = g.solver if g.solver in EXPLICIT else "RK45"
    out: list[tuple[str, str, dict[str, Any], dict[str, Any], str]] = []
    if g.solver not in SCIPY:
        out.append(
            (
                "galerkin",
                f"{g.solver} (the model's own integrator) against solve_ivp DOP853 at strict rtol 1e-8",
                {},
                {"galerkin.solver": "DOP853", **STRICT["galerkin"]},
                "solver",
            )
        )
    out += [
        (
            "galerkin",
            f"explicit {explicit} against implicit BDF (ode45 / ode15s), rtol {g.rtol:g}",
            {"galerkin.solver": explicit},
            {"galerkin.solver": "BDF"},
            "solver",
        ),
        (
            "galerkin",
            f"{scipy_method}: rtol {g.rtol:g} against strict rtol 1e-8",
            {"galerkin.solver": scipy_method},
            {"galerkin.solver": scipy_method, **STRICT["galerkin"]},
            "solver",
        ),
    ]
    m = ctx.scenario.mbs
    out.append(("mbs", f"Newton rtol {m.newton_rtol:g} against strict 1e-8", {}, STRICT["mbs"], "solver"))
    if m.integrator == "generalized_alpha":
        rho = OTHER_RHO if m.spectral_radius != OTHER_RHO else 0.5
        out.append(
            (
                "mbs",
                f"generalized_alpha, spectral radius {m.spectral_radius:g} against {rho:g} (both second "
                f"order, step {m.step:g} s)",
                {},
                {"mbs.spectral_radius": rho},
                "scheme",
            )
        )
    out += [
        ("mbs", f"{m.integrator} against {i} (information)", {}, {"mbs.integrator": i}, "info")
        for i in family("mbs").solvers
        if i != m.integrator
    ]
    return out


def _spec(ctx: Context, model: str, overrides: dict) -> RunSpec:
    return RunSpec(model, "dynamic", ctx.scenario.with_values(**overrides))


def plan(ctx: Context) -> list[RunSpec]:
    return [_spec(ctx, model, o) for model, _, a, b, _ in comparisons(ctx) for o in (a, b)]


def build(ctx: Context) -> Section:
    sec = Section(
        KEY,
        "6 Solvers",
        intro=(
            "The same equations integrated twice: an explicit against an implicit method, and the default against "
            "strict tolerances, for each formulation (the Galerkin model's own fixed-step modal integrator against a "
            "strict solve_ivp run; the multibody time step is studied in section 5)."
            " Where the same discrete equations are solved twice, every signal (filtered forces included) must agree "
            f"within {100 * tolerances.SOLVER_REL:g} % of its peak. The multibody formulation offers implicit "
            f"integrators only ({', '.join(family('mbs').solvers)}; an explicit scheme would need steps below the 0.25 ms in "
            "which the axial wave crosses a 1 m element). Its scheme check pairs two second-order generalized-alpha "
            "runs with different numerical damping at the same step: they are different discrete equations whose "
            "difference is the time-discretisation error, so it is held to the convergence tolerance of each kind "
            f"(deflections and angle {100 * tolerances.SCHEME_TOLERANCE['deflection']:g} %, filtered forces "
            f"{100 * tolerances.SCHEME_TOLERANCE['filtered force']:g} %; why: validation/tolerances.py). The "
            "first-order, dissipative Newmark variant (beta 0.3025, gamma 0.6) is compared for information only."
        ),
    )
    rocker = ctx.scenario.one_rocker
    rows: list[list[str]] = []
    for k, (model, label, oa, ob, gate) in enumerate(comparisons(ctx)):
        sa, sb = _spec(ctx, model, oa), _spec(ctx, model, ob)
        a, b = ctx.dynamic(sa), ctx.dynamic(sb)
        if a is None or b is None:
            sec.checks.append(ctx.failed(KEY, f"{model} {label}", sa if a is None else sb))
            continue
        pair = common_dynamic(a, b, rocker)
        if gate != "info":
            sec.checks += metrics.dynamic_checks(
                KEY,
                pair,
                (f"{model} A", f"{model} B"),
                ctx.scenario.rope.span,
                label=f"{model}, {label}",
                tolerance=GATES[gate],
            )
        window = metrics.checked_window(pair, ctx.scenario.rope.span)
        worst = max(
            (r for r in metrics.peak_rows(pair, window) if r["kind"] != "force"), key=lambda r: r["max_diff_rel"]
        )
        rows.append(
            [
                model,
                label,
                f"{a.wall_time_s:.2f}",
                f"{b.wall_time_s:.2f}",
                worst["signal"],
                f"{100 * worst['max_diff_rel']:.4f} %",
                _gate_text(gate),
            ]
        )
        sig = pair.under_cabin
        fig = overlay(pair.t, {f"{model} A": sig.a, f"{model} B": sig.b}, "w under cabin [m]", f"{model}: {label}")
        sec.figures.append(
            save(
                ctx.fig_dir,
                f"solvers_{k}",
                fig,
                {"t": pair.t, "a": sig.a, "b": sig.b},
                f"{model}, {label}: deflection under the cabin (A = first, B = second); difference below.",
            )
        )
    sec.tables.append(
        Table(
            "Solver cross-checks: wall times and the largest difference over all signals (raw forces excluded).",
            [
                "model",
                "comparison (A against B)",
                "wall A [s]",
                "wall B [s]",
                "worst signal",
                "max diff / peak",
                "held to",
            ],
            rows,
        )
    )
    return sec


def _gate_text(gate: str) -> str:
    if gate == "info":
        return "information (not checked)"
    if gate == "solver":
        return f"{100 * tolerances.SOLVER_REL:g} % (solver)"
    return "convergence tolerance per kind (scheme)"
