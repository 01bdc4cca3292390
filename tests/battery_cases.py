"""Battery scenarios shared by the battery tests of both formulations and the exact reference."""

from __future__ import annotations

from ropeway_spec.scenario import Scenario, from_dict, load_scenario
from validation import exact

#: Three levels, eight rollers at 49.9 .. 60.1 m (gaps 1.2 and 1.8 m) with the tops 0.75 m up.
EIGHT = (
    "support.level=["
    "{half_spacing=3.0, axle_height=0.25, mass=200.0, inertia=150.0},"
    "{half_spacing=1.5, axle_height=0.15, mass=60.0, inertia=20.0},"
    "{half_spacing=0.6, axle_height=0.1, mass=30.0, inertia=4.0}]"
)
#: Cabin positions of the static checks, m: left span, on the battery, right span.
POSITIONS = (20.0, 54.0, 80.0)


def battery(rollers: int, position: float, extra: list[str] | None = None) -> Scenario:
    """The built-in battery4 (or its eight-roller variant) with a moving weight standing at ``position``."""
    overrides = [f"cabin.position={position}", "cabin.load=force"] + (extra or [])
    return load_scenario("battery4", ([EIGHT] if rollers == 8 else []) + overrides)


def one_level(s: Scenario) -> Scenario:
    """The rocker scenario ``s`` written as a one-level battery."""
    data = s.to_dict()
    sup = data["support"]
    level = {new: sup.pop(old) for new, old in _ROCKER_KEYS.items()}
    sup["level"], sup["type"] = [level], "battery"
    return from_dict(data, source=f"{s.name} as a battery")


_ROCKER_KEYS = {
    "half_spacing": "half_spacing",
    "axle_height": "axle_height",
    "mass": "body_mass",
    "inertia": "body_inertia",
    "pivot_damping": "pivot_damping",
}


def exact_battery(s: Scenario):
    """(angles, forces, tops) of the exact string with the battery's beams in moment balance."""
    sup, rope, g = s.support, s.rope, s.simulation.gravity
    levels = [(lv.half_spacing, lv.axle_height, lv.mass) for lv in sup.level]
    loads = [(s.cabin.position, s.cabin.mass * g)] if s.cabin.load != "none" else []
    return exact.battery_statics(
        rope.span,
        rope.tension,
        rope.mass_per_length,
        g,
        sup.pivot,
        levels,
        sup.sheave_radius,
        sup.sheave_mass,
        sup.contact_stiffness,
        loads,
        normal=s.galerkin.roller_push == "normal",
    )
