"""Every tolerance of the validation in one place, each with the reason for it.

Relative tolerances are fractions (0.01 = 1 %). "Of the larger peak" means
the largest difference over the run divided by the larger of the two peak
magnitudes, so a signal crossing zero does not blow the ratio up.
"""

from __future__ import annotations

#: Static deflection lines, max sag, rocker angle and sheave forces, formulation
#: against formulation and against the exact string. The issue's target: a
#: 1 % error in sag is 3.5 mm on the seed's 0.35 m, the size of a contact
#: penetration, so anything larger is a modelling or convergence error.
STATIC_REL = 0.01

#: Rocker angles near zero (cabin above the pivot) are compared relative to the
#: largest |angle| over the static positions, not to their own tiny value; the
#: 1 % target then reads "1 % of the angle range the rocker actually covers".
ROCKER_SCALE_FLOOR_RAD = 1.0e-4

#: Static sheave forces, each relative to that sheave's own load (the larger of
#: the two forces compared), with the same 1 % target as the sag: relative to
#: the total support load a 1 % tolerance would let 2 % per sheave pass on a
#: two-sheave tower.
FORCE_REL = 0.01

#: A lifted sheave carries nothing and a nearly lifted one a load whose
#: relative error is meaningless (its force is the contact stiffness times a
#: fraction of a millimetre): the load a sheave's force difference is relative
#: to is at least this share of the total support load. A sheave carrying more
#: than a tenth of the total (every loaded sheave of the built-in scenarios) is
#: held to 1 % of its own load.
FORCE_FLOOR_SHARE = 0.1

#: Dynamic deflection (under the cabin, at the probes) and rocker angle: the
#: largest difference on the common time grid over the larger peak. 3 % is the
#: issue's target: penalty contact and rope elasticity make phase errors of a
#: few output steps unavoidable at 20 m/s.
DYNAMIC_REL = 0.03

#: Dynamic checks end when the cabin comes within this distance of the right
#: anchor, m (5 % of a 100 m span). There the rope under the cabin gets
#: infinitely stiff (S / distance), the cabin's suspension rings at a rising
#: frequency and each formulation resolves it differently (the multibody
#: sliding joint rings near the last element); the engineer's question, the
#: passage over the tower, is over by then. The figures and the peak table
#: still show the whole run.
ANCHOR_EXCLUSION_M = 5.0

#: Low-pass filtered sheave forces, largest difference over the larger peak.
#: Raw penalty-contact peaks ring at hundreds of hertz and move +-10 % with
#: element size and step; filtered at 20 Hz the finest levels of the two
#: formulations (256 modes, 400 elements) agree within 2.0-2.3 % on the
#: reference scenario, so 5 % separates a real disagreement from the residual
#: ringing.
FILTERED_FORCE_REL = 0.05

#: The moving constant force on a bare string (modal series and the exact
#: deflection under the load before the first reflection): the issue's 0.5 %.
MOVING_FORCE_REL = 0.005

#: The inertial mass crossing a bare string against the exact pantograph
#: solution (validation.exact.moving_mass_under_load) before the first
#: reflection: the deflection under the mass to the moving force's 0.5 % (the
#: same discretisations; measured at 200-400 kg, 20-40 m/s: Galerkin 128
#: modes <= 0.02 %, multibody 200 elements 0.05-0.11 %); the 20 Hz filtered
#: force of the mass to 2 %: measured Galerkin 128 modes <= 0.33 % (100-800 kg,
#: 10-40 m/s), multibody 200 elements 0.46 % (400 kg, 20 m/s), 1.02 % (400 kg,
#: 40 m/s), 1.19 % (200 kg, 20 m/s) (raw, its force rings +-16 % as the carriage crosses element nodes, so only
#: the filtered force is checked).
MOVING_MASS_DEFLECTION_REL = 0.005
MOVING_MASS_FORCE_REL = 0.02

#: String frequencies against n c / (2 L) (with EI): both models discretise a
#: smooth eigenproblem, the lowest modes converge fast; 0.5 % is far above the
#: discretisation error of the first five modes and below any modelling error.
FREQUENCY_REL = 0.005

#: Solver cross-checks at the same discretisation (explicit against implicit
#: with the same rtol, default against strict tolerances): the same discrete
#: equations integrated twice. With rtol 1e-6 the global error is of order
#: 1e-5 of the peak; contact switching adds event-timing errors, so 0.5 % of
#: the peak flags a solver problem without false alarms.
SOLVER_REL = 0.005

#: Share of each cross-formulation tolerance that one formulation's
#: discretisation may use. A default setting is "converged" when its distance
#: from the converged value (the Richardson estimate of a scalar, or the
#: finest level for a whole time history) is at most this share of the
#: tolerance the two formulations are held to: then discretisation alone
#: cannot use up the agreement budget, and the rest is left for the modelling
#: differences (section 7). Half: the budget split evenly between the two
#: independent error sources.
DISCRETISATION_SHARE = 0.5

#: The convergence tolerance per kind of quantity (the share above of the
#: cross-formulation tolerance of that kind): statics 0.5 %, dynamic
#: deflections and rocker angle 1.5 %, filtered forces 2.5 % of the peak.
CONVERGED_TOLERANCE = {
    "static": DISCRETISATION_SHARE * STATIC_REL,
    "dynamic": DISCRETISATION_SHARE * DYNAMIC_REL,
    "deflection": DISCRETISATION_SHARE * DYNAMIC_REL,
    "angle": DISCRETISATION_SHARE * DYNAMIC_REL,
    "filtered force": DISCRETISATION_SHARE * FILTERED_FORCE_REL,
}

#: Two different second-order time integrators at the same fixed step (the
#: multibody generalized-alpha at spectral radius 0.5 against 0.8) are not the
#: same discrete equations: they differ by their O(h^2) truncation errors,
#: i.e. by the time-discretisation error of the step. Their difference is held
#: to the convergence tolerance of its kind (above), not to SOLVER_REL (on the
#: reference scenario it is 0.2-1.1 % of the peak). The first-order,
#: dissipative Newmark variant (beta 0.3025, gamma 0.6) is shown for
#: information only: its difference (2-3.5 %) measures its numerical damping.
SCHEME_TOLERANCE = CONVERGED_TOLERANCE

#: The rocker's static moment balance of the vertical sheave forces, relative
#: to the moment F_max a of one sheave force: exact for point contact; circle
#: contact tilts each force by the rope's slope (~0.01), whose horizontal part
#: has the lever d + R, about 0.1 % of F a. 0.5 % still catches a wrong lever
#: or sign (errors of order 100 %).
MOMENT_REL = 0.005

#: Cut-off of the zero-phase low-pass filter for contact forces, Hz: above the
#: rope modes that carry the load transfer (the first ~10 string modes, below
#: 9 Hz) and below the penalty-contact ringing (sheave on 1e6 N/m: ~25 Hz and up).
FORCE_FILTER_HZ = 20.0

#: Order of the Butterworth low-pass filter (applied forward and backward,
#: so the effective order doubles and the phase is zero).
FORCE_FILTER_ORDER = 4

#: Lift-off detection across formulations: when a sheave first takes load and
#: when it finally lifts off (the ends of the first and the last lift-off
#: interval) may differ by this much, s (0.05 s = 1 m of cabin travel at
#: 20 m/s, the resolution of a contact gap of a few millimetres). Short
#: wave-driven bounces in between are listed, not gated: their timing hangs on
#: the contact model's ringing.
LIFTOFF_TIME_S = 0.05

# Section 8, the cable-way cabin (cableway.section) ---------------------------

#: Agreement of the two cable-way formulations over 8 s (the requirement), m and deg.
AGREE_M, AGREE_DEG = 1.0e-4, 1.0e-2
#: The seed's tolerance study: default against strict differ by less than these (m, deg).
SEED_TOLERANCE_M, SEED_TOLERANCE_DEG = 2.0e-4, 3.0e-3
#: Explicit against implicit at the seed's default tolerances: the seed plots up to
#: about 2e-3 m and 0.04 deg and calls that acceptable for engineering; 5 mm and
#: 0.05 deg is the line drawn here.
SOLVERS_M, SOLVERS_DEG = 5.0e-3, 5.0e-2
#: Static start held with the drum off: nothing may move by more than this, m and
#: deg (both models hold it to round-off and the ode solver's atol of 1e-12).
STATIC_M, STATIC_DEG = 1.0e-9, 1.0e-7
#: Largest energy change relative to the energy the displacement put in: the ode
#: model at rtol 1e-10, the mbs trapezoidal-type integrator's O(h^2) error at 5e-4 s.
ENERGY_ODE, ENERGY_MBS = 1.0e-7, 1.0e-4
#: "The same period": swing periods of the lightest and heaviest cabin within 2 %.
PERIOD_REL = 0.02

#: The filtered force is compared from one cut-off period after the entry to
#: one before the first reflection: the zero-phase filter's edge transients,
#: and the reference ends there.
MOVING_MASS_EDGE_S = 1.0 / FORCE_FILTER_HZ
