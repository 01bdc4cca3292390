"""The cable-way section of the validation report (``ropeway validate cableway``).

A section like every other (``plan(ctx)``, ``build(ctx) -> Section``). It runs both formulations (``ode``: cableway.ode, ``mbs``:
cableway.mbs), writes its figures and their CSV data into
``out_dir/figures`` and returns the checks and a markdown text that states
each of the seed's findings next to the figure that shows it (figure links
are relative to ``out_dir``). With ``quick`` the two formulations are compared
on the default run only and the studies run with the ``ode`` model alone;
otherwise every study case is compared too.

The measures of the seed's findings (swing_rms, swing_period, ...) are the
same functions the tests call.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from cableway.command import pair_differences, plot_series, plot_study, run_study, series, solve
from cableway.params import DEFAULT_TOLERANCES, PARAMETER_STUDIES, SOLVER_PAIRS, Cableway, load_cableway, study
from cableway.result import CablewayResult
from validation.cache import RunSpec
from validation.checks import Check, absolute, relative
from validation.outputs import write_csv
from validation.sections import FigureRef, Section
from validation.sections.context import Context
from validation.tolerances import (
    AGREE_DEG,
    AGREE_M,
    ENERGY_MBS,
    ENERGY_ODE,
    PERIOD_REL,
    SEED_TOLERANCE_DEG,
    SEED_TOLERANCE_M,
    SOLVERS_DEG,
    SOLVERS_M,
    STATIC_DEG,
    STATIC_M,
)

SECTION = "cableway"
#: The section needs no run of the validated scenario (it runs its own cable-way cases):
#: validation.building builds it in a worker process while the scenario's runs execute.
SCENARIO_FREE = True
#: Strict settings for comparing the formulations: the ode model far below the
#: difference looked for (rtol 1e-10), the mbs step where its second-order error
#: is about 5e-5 m at worst (alpha = 70 deg), half the tolerance below.
STRICT = {"ode_solver": "DOP853", "rtol": 1.0e-10, "atol": 1.0e-12, "mbs_step": 5.0e-4}


#: Figure file stems; the report uses the stem (underscores as spaces) as caption,
#: so each names what its figure shows.
FIGURES = {
    "default": "cableway_default_both_formulations",
    "difference": "cableway_default_mbs_minus_ode",
    "m3": "cableway_m3_heavier_cabin_swings_more_with_the_same_period",
    "cf": "cableway_cf_stiffer_suspension_smaller_bearing_excursion",
    "Dbeta20": "cableway_Dbeta20_larger_swing_damper_faster_decay_at_20_deg",
    "Dbeta70": "cableway_Dbeta70_larger_swing_damper_faster_decay_at_70_deg",
    "alpha": "cableway_alpha_steep_slope_weak_swing_trolley_coupling",
    "cs": "cableway_cs_towing_rope_stiffness",
    "d": "cableway_d_suspension_damping",
    "tolerance": "cableway_tolerance_rtol_1e-3_minus_1e-6",
    "solvers_ode": "cableway_solvers_RK45_minus_BDF",
    "solvers_mbs": "cableway_solvers_generalized_alpha_minus_trapezoidal",
}


def _image(key: str, caption: str) -> str:
    """A markdown image of a figure of this section (path relative to the report folder)."""
    return f"![{caption}](figures/{FIGURES[key]}.png)"


# Measures of the seed's findings -------------------------------------------------


def swing_rms(r: CablewayResult) -> float:
    """Root mean square of beta over the run, deg: how much the cabin swings."""
    return float(np.sqrt(np.mean(r.beta_deg**2)))


def swing_period(r: CablewayResult) -> float:
    """Swing period, s: twice the mean spacing of beta's zero crossings (interpolated)."""
    b, t = r.beta_deg[1:], r.t[1:]  # beta(0) = 0 is the start, not a crossing
    i = np.flatnonzero(np.sign(b[:-1]) * np.sign(b[1:]) < 0)
    if i.size < 2:
        raise ValueError("fewer than two zero crossings of beta")
    crossings = t[i] - b[i] * (t[i + 1] - t[i]) / (b[i + 1] - b[i])
    return float(2.0 * np.mean(np.diff(crossings)))


def bearing_amplitude(r: CablewayResult) -> float:
    """Largest excursion of the bearing from its static position, max |u - u(0)|, m."""
    return float(np.max(np.abs(r.u - r.u[0])))


def swing_decay(r: CablewayResult) -> float:
    """max |beta| in the second half of the run over max |beta| in the first half."""
    late = r.t >= r.t[-1] / 2
    return float(np.max(np.abs(r.beta_deg[late])) / np.max(np.abs(r.beta_deg[~late])))


def damper_influence(low: CablewayResult, high: CablewayResult) -> float:
    """How much a stronger swing damper changes the trolley: max |e_high - e_low| / max |e_low|."""
    return float(np.max(np.abs(high.excursion - low.excursion)) / np.max(np.abs(low.excursion)))


def bearing_influence(low: CablewayResult, high: CablewayResult) -> float:
    """How much a stronger swing damper changes the bearing: max |u_high - u_low| / max |u_low - u_low(0)|."""
    return float(np.max(np.abs(high.u - low.u)) / bearing_amplitude(low))


def swing_per_trolley(r: CablewayResult) -> float:
    """Swing amplitude per trolley excursion, max |beta| / max |s - s_d|, deg/m."""
    return float(np.max(np.abs(r.beta_deg)) / np.max(np.abs(r.excursion)))


def at_most(name: str, unit: str, value: float, limit: float, how: str) -> Check:
    """A one-sided check value <= limit: the difference is the excess over the limit
    (zero when it holds), the tolerance zero, both in the value's unit."""
    return Check(
        SECTION,
        name,
        unit,
        value,
        limit,
        max(0.0, value - limit),
        0.0,
        "absolute",
        f"{how}; one-sided: value <= reference, difference = the excess",
    )


def agreement(name: str, a: CablewayResult, b: CablewayResult, tol_m: float, tol_deg: float, how: str) -> list[Check]:
    """Checks on max |a - b| of s, u and beta on the common grid."""
    diff = pair_differences(a, b)
    return [
        absolute(SECTION, f"{name}: max |d{key}|", unit, diff[key], 0.0, tol, how)
        for key, unit, tol in (("s", "m", tol_m), ("u", "m", tol_m), ("beta_deg", "deg", tol_deg))
    ]


# Figures with their data ----------------------------------------------------------


def _save(fig, lines, folder: Path, stem: str) -> Path:
    """Write a figure and the CSV of its lines (t plus one column per line and output)."""
    folder.mkdir(parents=True, exist_ok=True)
    columns = {"t": lines[0][1]}
    for label, _, values in lines:
        key = label.replace(" ", "").replace(",", "_")
        columns |= {f"{key}:{field}": v for field, v in values.items()}
    write_csv(folder / f"{stem}.csv", columns)
    fig.savefig(folder / f"{stem}.png", dpi=110)
    return folder / f"{stem}.png"


# The section ------------------------------------------------------------------------


def plan(ctx: Context) -> list[RunSpec]:
    """No cached runs: the section runs its own (cheap) cable-way cases in build."""
    return []


def build(ctx: Context) -> Section:
    """Run and compare both formulations; write figures into ``ctx.out_dir/figures``.

    With ``ctx.quick`` the formulations are compared on the default run only
    (studies with the ode model alone, at its default tolerances). Raises
    SolverError or ScenarioError like the models.
    """
    folder = ctx.fig_dir
    base = load_cableway()
    strict = base.replace(**STRICT)
    parts = [
        _default_part(strict, folder),
        _static_part(base),
        _energy_part(base),
        _studies_part(base if ctx.quick else strict, folder, compare=not ctx.quick),
        _tolerance_part(base, folder),
        _solvers_part(base, folder, with_mbs=not ctx.quick),
    ]
    text = "\n\n".join(part[2] for part in parts if part[2])
    figures = [_figure_ref(ctx.out_dir, path) for part in parts for path in part[1]]
    return Section(
        SECTION,
        "8 The cable-way cabin (trolley, sprung bearing, swinging cabin)",
        intro=text,
        checks=[c for part in parts for c in part[0]],
        figures=[f for f in figures if f.png.as_posix() not in text],
    )  # the text shows the others


def _figure_ref(out_dir: Path, png: Path) -> FigureRef:
    rel = png.resolve().relative_to(out_dir.resolve())
    return FigureRef(rel, rel.with_suffix(".csv"), png.stem.replace("_", " "))


def _default_part(strict: Cableway, folder: Path) -> tuple[list[Check], list[Path], str]:
    ode, mbs = solve(strict, "ode"), solve(strict, "mbs")
    how = (
        f"both formulations from their own static equilibrium, ode DOP853 rtol 1e-10, mbs "
        f"generalized-alpha h = {strict.mbs_step:g} s; max over the {ode.t.size} output times"
    )
    checks = agreement("default run, mbs vs ode", mbs, ode, AGREE_M, AGREE_DEG, how)
    both, diff = [series("ode", ode), series("mbs", mbs)], [series("mbs - ode", mbs, ode)]
    figs = [
        _save(plot_series(both, "Default run, both formulations"), both, folder, FIGURES["default"]),
        _save(plot_series(diff, "Default run, mbs - ode", difference=True), diff, folder, FIGURES["difference"]),
    ]
    d = pair_differences(mbs, ode)
    text = (
        f"### Cable-way cabin: the two formulations\n\nHand-derived equations of motion (`ode`) against "
        f"the Exudyn rigid-body model (`mbs`), seed parameters, 8 s. Largest differences: s {d['s']:.2e} m, "
        f"u {d['u']:.2e} m, beta {d['beta_deg']:.2e} deg (limits {AGREE_M:g} m, {AGREE_DEG:g} deg).\n\n"
        f"{_image('default', 'Default run, both formulations')}\n\n"
        f"{_image('difference', 'Default run, mbs - ode')}"
    )
    return checks, figs, text


def _static_part(base: Cableway) -> tuple[list[Check], list[Path], str]:
    held = base.replace(w0=0.0, **STRICT)
    checks: list[Check] = []
    lines: list[Path] = []
    a = math.radians(base.alpha)
    u0 = (base.m2 + base.m3) * base.g * math.cos(a) / base.cf
    for model in ("ode", "mbs"):
        r = solve(held, model)
        how = "drum off (w0 = 0) from the model's start; largest change over 8 s"
        checks += [
            absolute(
                SECTION,
                f"static start held, {model}: max |s - s(0)|",
                "m",
                float(np.max(np.abs(r.s - r.s[0]))),
                0.0,
                STATIC_M,
                how,
            ),
            absolute(
                SECTION,
                f"static start held, {model}: max |u - u(0)|",
                "m",
                float(np.max(np.abs(r.u - r.u[0]))),
                0.0,
                STATIC_M,
                how,
            ),
            absolute(
                SECTION,
                f"static start held, {model}: max |beta|",
                "deg",
                float(np.max(np.abs(r.beta_deg))),
                0.0,
                STATIC_DEG,
                how,
            ),
        ]
        if model == "mbs":  # Exudyn's own static solve against the closed form
            checks += [
                absolute(
                    SECTION,
                    "mbs static s0 vs -(m1+m2+m3) g sin(a)/cs",
                    "m",
                    float(r.s[0]),
                    base.s0,
                    STATIC_M,
                    "Exudyn SolveStatic",
                ),
                absolute(
                    SECTION,
                    "mbs static u0 vs (m2+m3) g cos(a)/cf",
                    "m",
                    float(r.u[0]),
                    u0,
                    STATIC_M,
                    "Exudyn SolveStatic",
                ),
            ]
    text = (
        f"### Cable-way cabin: static start and energy\n\nThe start is each model's own static equilibrium; "
        f"Exudyn's static solve gives s0 = {base.s0:.6f} m and u0 = (m2 + m3) g cos(alpha) / cf = {u0:.6f} m "
        f"(the seed's start value m3 g cos(alpha) / cf = {base.m3 * base.g * math.cos(a) / base.cf:.6f} m leaves "
        f"out the bearing's weight). Held with the drum off, nothing moves by more than {STATIC_M:g} m / {STATIC_DEG:g} deg."
    )
    return checks, lines, text


#: The displaced, undamped, undriven system of the energy check.
ENERGY_CASE = {"w0": 0.0, "d": 0.0, "Dbeta": 0.0, "s_offset": 0.05, "u_offset": 0.02, "beta_offset": 20.0}


def energy_history(cw: Cableway, model: str) -> np.ndarray:
    """Total energy on the output grid, J, as each formulation reports it.

    Both count gravity from y = 0 and the springs from their rest lengths, with
    the drum at rest, so the two are comparable in absolute terms.
    """
    return solve(cw, model).energy


def _energy_part(base: Cableway) -> tuple[list[Check], list[Path], str]:
    from cableway import ode

    cw = base.replace(**ENERGY_CASE, **STRICT)
    put_in = float(ode.energy(cw, ode.initial_state(cw))[0] - ode.energy(cw, ode.equilibrium(cw))[0])
    checks = []
    for model, tol in (("ode", ENERGY_ODE), ("mbs", ENERGY_MBS)):
        energy = energy_history(cw, model)
        checks.append(
            relative(
                SECTION,
                f"energy conserved, {model}: max |E - E(0)| / (E(0) - E_rest)",
                "J",
                float(np.max(np.abs(energy - energy[0]))),
                0.0,
                tol,
                f"drum off, d = Dbeta = 0, start displaced by s 0.05 m, u 0.02 m, beta 20 deg "
                f"(E(0) - E_rest = {put_in:.1f} J); 8 s",
                scale=put_in,
            )
        )
    return checks, [], ""


def _studies_part(strict: Cableway, folder: Path, compare: bool) -> tuple[list[Check], list[Path], str]:
    checks, figs, ode = [], [], {}
    for name in PARAMETER_STUDIES:
        plan = study(name, strict, "ode")
        ode[name] = run_study(plan, "ode")
        lines = [series(c.label, r) for c, r in zip(plan.cases, ode[name])]
        figs.append(_save(plot_study(plan, ode[name]), lines, folder, FIGURES[name]))
        if compare:
            for case, r_ode, r_mbs in zip(plan.cases, ode[name], run_study(plan, "mbs")):
                checks += agreement(
                    f"study {name}, {case.label}, mbs vs ode",
                    r_mbs,
                    r_ode,
                    AGREE_M,
                    AGREE_DEG,
                    f"strict settings as the default run; max over {r_ode.t.size} output times",
                )
    found, text = _findings(ode)
    return checks + found, figs, text


def _findings(ode: dict[str, list[CablewayResult]]) -> tuple[list[Check], str]:
    """The seed's qualitative findings as checks on the ode runs of the studies, with the text."""
    checks = []
    m3, cf = ode["m3"], ode["cf"]
    rms = [swing_rms(r) for r in m3]
    periods = [swing_period(r) for r in m3]
    lo: float
    hi: float
    for (lo, hi), (a, b) in zip(((300, 450), (450, 600)), ((0, 1), (1, 2))):
        checks.append(
            at_most(
                f"heavier cabin swings more: RMS beta, m3 {lo} kg <= {hi} kg",
                "deg",
                rms[a],
                rms[b],
                "root mean square of beta over 8 s, ode model",
            )
        )
    checks.append(
        relative(
            SECTION,
            "heavier cabin, same swing period: m3 600 kg vs 300 kg",
            "s",
            periods[2],
            periods[0],
            PERIOD_REL,
            "twice the mean spacing of beta's zero crossings",
        )
    )
    amp = [bearing_amplitude(r) for r in cf]
    for (lo, hi), (a, b) in zip(((1e4, 3e4), (3e4, 5e4)), ((0, 1), (1, 2))):
        checks.append(
            at_most(
                f"stiffer suspension, smaller bearing excursion: cf {hi:g} <= {lo:g} N/m",
                "m",
                amp[b],
                amp[a],
                "max |u - u(0)| over 8 s",
            )
        )
    decay = {n: [swing_decay(r) for r in ode[n]] for n in ("Dbeta20", "Dbeta70")}
    dampers = PARAMETER_STUDIES["Dbeta20"][3]
    for name, values in decay.items():
        for a, b in ((0, 1), (1, 2)):
            checks.append(
                at_most(
                    f"larger swing damper, faster decay at alpha {name[-2:]} deg: Dbeta {dampers[b]:g} "
                    f"<= {dampers[a]:g} N m s",
                    "1",
                    values[b],
                    values[a],
                    "max |beta| over the second half of the run / over the first half",
                )
            )
    influence = {n: damper_influence(ode[n][0], ode[n][2]) for n in ("Dbeta20", "Dbeta70")}
    checks.append(
        at_most(
            "steep slope, weak swing-trolley coupling: damper influence at 70 <= 20 deg",
            "1",
            influence["Dbeta70"],
            influence["Dbeta20"],
            "max |e(Dbeta 3800) - e(Dbeta 800)| / max |e(Dbeta 800)|, e = s - s_d",
        )
    )
    on_bearing = {n: bearing_influence(ode[n][0], ode[n][2]) for n in ("Dbeta20", "Dbeta70")}
    ratio = [swing_per_trolley(r) for r in ode["alpha"]]
    for a, b, lo, hi in ((0, 1, 20, 45), (1, 2, 45, 70)):
        checks.append(
            at_most(
                f"steep slope, less swing per trolley excursion: alpha {hi} <= {lo} deg",
                "deg/m",
                ratio[b],
                ratio[a],
                "max |beta| / max |s - s_d|",
            )
        )
    return checks, _findings_text(rms, periods, amp, decay, influence, on_bearing, ratio)


def _findings_text(rms, periods, amp, decay, influence, on_bearing, ratio) -> str:
    join = " / ".join
    return "\n\n".join(
        [
            "### Cable-way cabin: the seed's findings (ode model, 8 s each)",
            f"**A heavier cabin swings more with the same period.** RMS of beta {join(f'{v:.2f}' for v in rms)} deg "
            f"for m3 = 300 / 450 / 600 kg (I3 = m3 x 1 m^2); swing period {join(f'{v:.3f}' for v in periods)} s.",
            _image("m3", "Variation of the cabin mass m3"),
            f"**A stiffer suspension shrinks the bearing's excursion.** max |u - u(0)| = {join(f'{v:.4f}' for v in amp)} m "
            f"for cf = 1e4 / 3e4 / 5e4 N/m.",
            _image("cf", "Variation of the suspension stiffness cf"),
            f"**A larger rotational damper makes the swing decay faster.** Late over early swing amplitude (max |beta| "
            f"in the second half of the run over the first half) for Dbeta = 800 / 2300 / 3800 N m s: "
            f"{join(f'{v:.3f}' for v in decay['Dbeta20'])} at alpha = 20 deg, "
            f"{join(f'{v:.3f}' for v in decay['Dbeta70'])} at 70 deg (at 70 deg the gain beyond 2300 N m s is small).",
            _image("Dbeta20", "Variation of the rotational damper Dbeta at alpha = 20 deg"),
            _image("Dbeta70", "Variation of the rotational damper Dbeta at alpha = 70 deg"),
            f"**At a steep slope the swing couples weakly to the trolley.** Raising Dbeta from 800 to 3800 N m s changes "
            f"the trolley's excursion by {influence['Dbeta20']:.3f} of its amplitude at 20 deg but by "
            f"{influence['Dbeta70']:.3f} at 70 deg (figures above); the swing per trolley excursion falls "
            f"{join(f'{v:.0f}' for v in ratio)} deg/m for alpha = 20 / 45 / 70 deg. The seed also says the suspension "
            f"decouples at the steep slope; this model does not show that (the same damper change moves u by "
            f"{on_bearing['Dbeta20']:.3f} of its amplitude at 20 deg and {on_bearing['Dbeta70']:.3f} at 70 deg), so it "
            f"is not claimed.",
            _image("alpha", "Variation of the inclination alpha"),
            "The towing-rope stiffness and suspension damping studies, shown without a check:",
            _image("cs", "Variation of the towing-rope stiffness cs"),
            _image("d", "Variation of the suspension damping d"),
        ]
    )


def _tolerance_part(base: Cableway, folder: Path) -> tuple[list[Check], list[Path], str]:
    plan = study("tolerance", base, "ode")
    seed_pair = run_study(plan, "ode")
    fig = _save(
        plot_study(plan, seed_pair),
        [series(plan.pairs[0][2], seed_pair[0], seed_pair[1])],
        folder,
        FIGURES["tolerance"],
    )
    ours = solve(base, "ode")
    reference = solve(base.replace(rtol=1.0e-10, atol=1.0e-12), "ode")
    checks = agreement(
        f"default rtol {base.rtol:g} / atol {base.atol:g} vs rtol 1e-10 / atol 1e-12 ({base.ode_solver})",
        ours,
        reference,
        SEED_TOLERANCE_M,
        SEED_TOLERANCE_DEG,
        "the seed's tolerance study limits",
    )
    d = pair_differences(*seed_pair)
    text = (
        f"### Cable-way cabin: integration tolerances\n\nThe seed's pair, {base.ode_solver} at rtol 1e-3 / atol 1e-6 "
        f"against rtol 1e-6 / atol 1e-8, differs here by s {d['s']:.1e} m, u {d['u']:.1e} m, beta {d['beta_deg']:.1e} deg "
        f"(the seed, MATLAB ode45: below 2e-4 m and 3e-3 deg). scipy weighs the error estimate with an RMS norm over "
        f"the six states where MATLAB takes the largest component, so the same rtol is looser here; the project default "
        f"is therefore rtol {base.rtol:g} / atol {base.atol:g}, checked against rtol 1e-10 with the seed's limits."
        f"\n\n{_image('tolerance', 'RK45 at rtol 1e-3 / atol 1e-6 minus rtol 1e-6 / atol 1e-8')}"
    )
    return checks, [fig], text


def _solvers_part(base: Cableway, folder: Path, with_mbs: bool) -> tuple[list[Check], list[Path], str]:
    checks, figs, worst = [], [], []
    for model in ("ode", "mbs") if with_mbs else ("ode",):
        plan = study("solvers", base, model)
        results = run_study(plan, model)
        lines = [series(label, results[i], results[j]) for i, j, label in plan.pairs]
        figs.append(_save(plot_study(plan, results), lines, folder, FIGURES[f"solvers_{model}"]))
        explicit, implicit = SOLVER_PAIRS[model]
        tols = (SOLVERS_M, SOLVERS_DEG) if model == "ode" else (AGREE_M, AGREE_DEG)
        for i, j, label in plan.pairs:
            checks += agreement(
                f"{explicit} vs {implicit}, {label}",
                results[i],
                results[j],
                *tols,
                "rtol 1e-3 / atol 1e-6 (the seed's defaults)" if model == "ode" else f"h = {base.mbs_step:g} s",
            )
            if model == "ode":
                worst.append(pair_differences(results[i], results[j])["s"])
    checks.append(
        at_most(
            "explicit vs implicit: largest difference at the steep slope (20 deg <= 70 deg)",
            "m",
            worst[0],
            worst[-1],
            "max |ds| RK45 - BDF at alpha 20 against 70 deg",
        )
    )
    rt, at = DEFAULT_TOLERANCES
    text = (
        f"### Cable-way cabin: explicit against implicit\n\nRK45 against BDF (the seed's ode45 against ode15s) at "
        f"rtol {rt:g} / atol {at:g} for alpha = 20 / 45 / 70 deg: max |ds| = "
        f"{' / '.join(f'{w:.1e}' for w in worst)} m, largest at the steep slope as the seed found."
        f"\n\n{_image('solvers_ode', 'RK45 minus BDF at the seed default tolerances, per inclination')}"
    )
    return checks, figs, text
