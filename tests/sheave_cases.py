"""One fixed sheave lifting the bare rope: the point-contact case shared by the multibody contact tests."""

from __future__ import annotations

from ropeway_spec.scenario import Scenario, load_scenario
from validation.exact import string_static

#: The sheave's place and top, m.
SHEAVE_X, SHEAVE_TOP = 50.0, 0.3


def one_sheave(stiffness: float, extra: tuple[str, ...] = ()) -> Scenario:
    """The bare string on one fixed sheave of contact stiffness ``stiffness`` (N/m), no cabin."""
    return load_scenario(
        "bare-string",
        [
            "cabin.load=none",
            "support.type=fixed",
            f"support.sheave_x=[{SHEAVE_X}]",
            f"support.sheave_top=[{SHEAVE_TOP}]",
            f"support.contact_stiffness={stiffness}",
            *extra,
        ],
    )


def exact_force(s: Scenario, stiffness: float) -> float:
    """The sheave's force on the exact string on a point spring of ``stiffness`` (N/m) at its top, N."""
    _, forces = string_static(
        [SHEAVE_X],
        s.rope.span,
        s.rope.tension,
        s.rope.mass_per_length,
        s.simulation.gravity,
        springs=[(SHEAVE_X, SHEAVE_TOP, stiffness)],
    )
    return float(forces[0])
