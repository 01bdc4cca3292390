"""The cable-way cabin: parameters of the trolley, bearing and cabin system.

Geometry (fixed so that every formulation gives the same numbers): the track
rope is a straight line through the origin inclined at ``alpha`` to the
horizontal; e_t = (cos alpha, sin alpha) points uphill along it and
e_n = (sin alpha, -cos alpha) is its normal, below the rope.

- Trolley, mass m1, at s e_t, towed by a spring cs to the rope's end on the
  winding drum: force cs (w0 R t - s) along e_t for t > 0, -cs s before.
- Bearing, mass m2, at s e_t + (r + u) e_n, sliding along e_n relative to the
  trolley on a spring cf (u = 0 is the spring's rest position) and a damper d.
- Cabin, mass m3, inertia I3 about its centre of mass, hinged at the bearing;
  its centre of mass at distance l from the hinge, at the angle beta from the
  vertical (beta = 0 straight down, beta > 0 swinging back, downhill, i.e.
  clockwise); a rotational damper Dbeta acts on beta-dot.
- Gravity g acts on all three bodies, -y.

Defaults are the seed's ``values.m``. Angles are in degrees (alpha) and
degrees per second (w0) as the seed gives them; everything else is SI. I3 does
not follow m3 unless it is set. The parameters live in a ``[cableway]`` table
of an optional TOML file and can be overridden with ``--set cableway.m3=450``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ropeway_spec.tomlio import apply_overrides, build, data_hash, fail_if, read_toml

#: Integrators of the equation-of-motion model by name (scipy's solve_ivp methods).
ODE_SOLVERS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
#: Exudyn integrators of the rigid-body model by name (see cableway.mbs).
MBS_SOLVERS = ("generalized_alpha", "trapezoidal")


@dataclass(frozen=True)
class Cableway:
    """One cable-way cabin run: physics, initial displacement, solver settings."""

    m1: float = 50.0
    """Trolley mass, kg."""
    m2: float = 10.0
    """Cabin bearing mass, kg."""
    m3: float = 300.0
    """Cabin mass, kg."""
    I3: float = 300.0
    """Cabin moment of inertia about its centre of mass, kg m^2 (the seed's m3 x 1 m^2)."""
    g: float = 9.81
    """Gravitational acceleration, m/s^2."""
    alpha: float = 35.0
    """Inclination of the track rope to the horizontal, deg."""
    w0: float = 180.0
    """Rotary speed of the drive roll after switch-on, deg/s."""
    R: float = 1.0
    """Radius of the drive roll, m (the drum pulls at w0 R)."""
    cf: float = 8.0e4
    """Stiffness of the bearing spring (suspension), N/m."""
    cs: float = 5.0e4
    """Stiffness of the towing rope, N/m."""
    d: float = 1.0e3
    """Damping constant of the bearing (suspension), N s/m."""
    Dbeta: float = 800.0
    """Rotational damper constant between bearing and cabin, N m s."""
    l: float = 2.0
    """Distance from the hinge to the cabin's centre of mass, m."""
    r: float = 0.6
    """Distance from the rope to the bearing at u = 0, m."""
    duration: float = 8.0
    """Simulated time, s."""
    output_step: float = 0.01
    """Output sampling interval, s."""
    s_offset: float = 0.0
    """Initial displacement of the trolley from the equilibrium along e_t, m (tests)."""
    u_offset: float = 0.0
    """Initial displacement of the bearing from the equilibrium along e_n, m (tests)."""
    beta_offset: float = 0.0
    """Initial cabin angle, deg (the equilibrium has beta = 0; tests)."""
    ode_solver: str = "RK45"
    """Integrator of the equation-of-motion model, one of ODE_SOLVERS."""
    rtol: float = 1.0e-6
    """Relative tolerance of the equation-of-motion integrator."""
    atol: float = 1.0e-8
    """Absolute tolerance of the equation-of-motion integrator (m, rad, m/s, rad/s)."""
    mbs_solver: str = "generalized_alpha"
    """Exudyn integrator of the rigid-body model, one of MBS_SOLVERS."""
    mbs_step: float = 1.0e-3
    """Largest time step of the rigid-body model, s (reduced to divide output_step)."""
    mbs_spectral_radius: float = 1.0
    """Spectral radius at infinity of generalized-alpha (1 = no numerical damping)."""

    def to_dict(self) -> dict[str, Any]:
        """The resolved parameters as plain data."""
        return dataclasses.asdict(self)

    def hash(self) -> str:
        """SHA-256 (first 16 hex digits) of the resolved parameters."""
        return data_hash(self.to_dict())

    def replace(self, **values: Any) -> Cableway:
        """A copy with some parameters changed, validated again."""
        changed = dataclasses.replace(self, **values)
        fail_if(check(changed), "cableway")
        return changed

    @property
    def total_mass(self) -> float:
        """m1 + m2 + m3, kg."""
        return self.m1 + self.m2 + self.m3

    @property
    def s0(self) -> float:
        """Static trolley position -(m1 + m2 + m3) g sin(alpha) / cs, m."""
        return -self.total_mass * self.g * math.sin(math.radians(self.alpha)) / self.cs

    @property
    def drum_speed(self) -> float:
        """Speed w0 R of the towing rope's end after switch-on, m/s."""
        return math.radians(self.w0) * self.R


def load_cableway(source: str | Path | None = None, overrides: list[str] | None = None) -> Cableway:
    """Parameters from an optional TOML file's ``[cableway]`` table plus overrides.

    Raises :class:`ropeway_spec.errors.ScenarioError` naming every bad key.
    """
    data = read_toml(Path(source)) if source is not None else {}
    return from_dict(apply_overrides(data, overrides or []), source=str(source or "cableway"))


def from_dict(data: dict[str, Any], source: str = "cableway") -> Cableway:
    """Build and validate from plain data ``{"cableway": {...}}``."""
    problems = [f"{key}: unknown key" for key in data if key != "cableway"]
    cableway = build(Cableway, data.get("cableway", {}), "cableway", problems)
    problems.extend(check(cableway))
    fail_if(problems, source)
    return cableway


def check(c: Cableway) -> list[str]:
    """Every range problem of well-typed parameters."""
    positive = (
        "m1",
        "m2",
        "m3",
        "I3",
        "g",
        "R",
        "cf",
        "cs",
        "l",
        "r",
        "duration",
        "output_step",
        "rtol",
        "atol",
        "mbs_step",
    )
    problems = [f"cableway.{k}: must be > 0, got {getattr(c, k)}" for k in positive if not getattr(c, k) > 0]
    problems += [f"cableway.{k}: must be >= 0, got {getattr(c, k)}" for k in ("d", "Dbeta") if getattr(c, k) < 0]
    if not -90.0 < c.alpha < 90.0:
        problems.append(f"cableway.alpha: must be between -90 and 90 deg, got {c.alpha}")
    if not -90.0 < c.beta_offset < 90.0:
        problems.append(f"cableway.beta_offset: must be between -90 and 90 deg, got {c.beta_offset}")
    if c.r + c.u_offset <= 0:
        problems.append(f"cableway.u_offset: the bearing would start at or above the rope ({c.u_offset} m)")
    if c.output_step > c.duration > 0:
        problems.append(f"cableway.output_step: {c.output_step} s is longer than the duration")
    for key, options in (("ode_solver", ODE_SOLVERS), ("mbs_solver", MBS_SOLVERS)):
        if getattr(c, key) not in options:
            problems.append(f"cableway.{key}: must be one of {', '.join(options)}; got {getattr(c, key)!r}")
    if not 0.0 <= c.mbs_spectral_radius <= 1.0:
        problems.append(f"cableway.mbs_spectral_radius: must be in [0, 1], got {c.mbs_spectral_radius}")
    return problems


@dataclass(frozen=True)
class StudyCase:
    """One run of a study."""

    label: str
    """Legend text, e.g. "m3 = 450 kg"."""
    stem: str
    """File stem of its CSV, e.g. "m3=450"."""
    cableway: Cableway


@dataclass(frozen=True)
class Study:
    """A set of runs; ``pairs`` (index, index, label) are plotted as differences."""

    name: str
    title: str
    cases: tuple[StudyCase, ...]
    pairs: tuple[tuple[int, int, str], ...] = ()


#: The seed's parameter studies: name -> (title, parameter, unit, values, fixed changes).
PARAMETER_STUDIES: dict[str, tuple[str, str, str, tuple[float, ...], dict[str, float]]] = {
    "m3": ("cabin mass m3 (I3 = m3 x 1 m^2)", "m3", "kg", (300.0, 450.0, 600.0), {}),
    "cs": ("towing-rope stiffness cs", "cs", "N/m", (1.0e4, 5.5e4, 1.0e5), {}),
    "cf": ("suspension stiffness cf", "cf", "N/m", (1.0e4, 3.0e4, 5.0e4), {}),
    "d": ("suspension damping d", "d", "N s/m", (500.0, 1500.0, 2500.0), {}),
    "Dbeta20": (
        "rotational damper Dbeta at alpha = 20 deg",
        "Dbeta",
        "N m s",
        (800.0, 2300.0, 3800.0),
        {"alpha": 20.0},
    ),
    "Dbeta70": (
        "rotational damper Dbeta at alpha = 70 deg",
        "Dbeta",
        "N m s",
        (800.0, 2300.0, 3800.0),
        {"alpha": 70.0},
    ),
    "alpha": ("track-rope inclination alpha", "alpha", "deg", (20.0, 45.0, 70.0), {}),
}
#: The seed's numerical checks (their cases depend on the model family).
NUMERICS_STUDIES = ("tolerance", "solvers")
STUDY_NAMES = (*PARAMETER_STUDIES, *NUMERICS_STUDIES)
#: The seed's default (MATLAB ode45) and strict tolerances, (rtol, atol).
DEFAULT_TOLERANCES, STRICT_TOLERANCES = (1.0e-3, 1.0e-6), (1.0e-6, 1.0e-8)
#: Explicit and implicit method of each family (the seed's ode45 and ode15s).
SOLVER_PAIRS = {"ode": ("RK45", "BDF"), "mbs": ("generalized_alpha", "trapezoidal")}


def study(name: str, base: Cableway, model: str = "ode") -> Study:
    """The cases of a study by name, built on ``base`` (model "ode" or "mbs")."""
    if name in PARAMETER_STUDIES:
        return _parameter_study(name, base)
    if name == "tolerance":
        return _tolerance_study(base, model)
    if name == "solvers":
        return _solver_study(base, model)
    fail_if([f"study: must be one of {', '.join(STUDY_NAMES)}; got {name!r}"], "cableway")
    raise AssertionError("unreachable")


def _parameter_study(name: str, base: Cableway) -> Study:
    title, key, unit, values, fixed = PARAMETER_STUDIES[name]
    cases = []
    for value in values:
        changes = {**fixed, key: value} | ({"I3": value * 1.0} if key == "m3" else {})
        cases.append(StudyCase(f"{key} = {value:g} {unit}", f"{key}={value:g}", base.replace(**changes)))
    return Study(name, f"Variation of the {title}", tuple(cases))


def _tolerance_study(base: Cableway, model: str) -> Study:
    if model == "ode":
        runs = [
            (f"rtol {rt:g}, atol {at:g}", f"rtol={rt:g}", {"rtol": rt, "atol": at})
            for rt, at in (DEFAULT_TOLERANCES, STRICT_TOLERANCES)
        ]
    else:
        runs = [(f"h = {h:g} s", f"step={h:g}", {"mbs_step": h}) for h in (base.mbs_step, base.mbs_step / 4)]
    cases = tuple(StudyCase(label, stem, base.replace(**changes)) for label, stem, changes in runs)
    return Study(
        "tolerance",
        "Difference between default and strict integration settings",
        cases,
        ((0, 1, f"({cases[0].label}) - ({cases[1].label})"),),
    )


def _solver_study(base: Cableway, model: str) -> Study:
    key = "ode_solver" if model == "ode" else "mbs_solver"
    tolerances = dict(zip(("rtol", "atol"), DEFAULT_TOLERANCES)) if model == "ode" else {}
    cases, pairs = [], []
    for alpha in PARAMETER_STUDIES["alpha"][3]:
        for solver in SOLVER_PAIRS[model]:
            cases.append(
                StudyCase(
                    f"{solver}, alpha = {alpha:g} deg",
                    f"{solver}_alpha={alpha:g}",
                    base.replace(alpha=alpha, **{key: solver}, **tolerances),
                )
            )
        pairs.append((len(cases) - 2, len(cases) - 1, f"alpha = {alpha:g} deg"))
    explicit, implicit = SOLVER_PAIRS[model]
    return Study("solvers", f"Difference {explicit} - {implicit} across the inclination", tuple(cases), tuple(pairs))
