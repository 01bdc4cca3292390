"""Several-tower scenarios shared by the tower tests of both formulations and the exact reference."""

from __future__ import annotations

from ropeway_spec.scenario import Scenario, from_dict, load_scenario

#: Cabin positions of the static checks, m: between the towers, and right of the second one.
POSITIONS = (48.0, 80.0)

#: battery4's two levels (four rollers at +-1.5 and +-3.5 m from the pivot, tops 0.75 m up).
_LEVELS = [
    {"half_spacing": 2.5, "axle_height": 0.3, "mass": 150.0, "inertia": 100.0},
    {"half_spacing": 1.0, "axle_height": 0.2, "mass": 40.0, "inertia": 8.0},
]


def _battery(x: float) -> dict:
    return {"type": "battery", "pivot": [x, 0.0], "sheave_radius": 0.25, "sheave_mass": 40.0, "level": _LEVELS}


def fixed_and_rocker(position: float, extra: list[str] | None = None) -> Scenario:
    """The built-in towers2 (a fixed tower at 30 m, a rocker at 65 m) with a moving weight standing at ``position``."""
    return load_scenario("towers2", [f"cabin.position={position}", "cabin.load=force", *(extra or [])])


def two_batteries(position: float, extra: list[str] | None = None) -> Scenario:
    """towers2's rope with two battery4 batteries, pivots at 30 m and 70 m, and a weight at ``position``."""
    data = fixed_and_rocker(position, extra).to_dict()
    data["support"] = [_battery(30.0), _battery(70.0)]
    return from_dict(data, source="two batteries")
