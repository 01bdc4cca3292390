"""The oscillator cabin hangs from the exact string's kink (mbs.kink_compliance, mbs_ropeway.kink)."""

from __future__ import annotations

from types import SimpleNamespace

import exudyn as exu
import numpy as np
import pytest

from mbs_ropeway.cabin import suspension
from mbs_ropeway.kink import kink_compliance
from mbs_ropeway.model import simulate
from mbs_ropeway.static import settle
from ropeway_spec.scenario import load_scenario
from validation.exact import string_static

G = 9.81


def _mesh(points: np.ndarray) -> SimpleNamespace:
    """Mesh points as RopeItems holds them."""
    return SimpleNamespace(x_ref=points)


def test_the_missing_compliance_is_the_element_error_and_shrinks_with_the_element():
    # A C1 cubic mesh under a point load is stiffer than the string at the load: the difference is
    # positive, periodic over the elements and proportional to the element length (EI -> 0).
    S = 196200.0
    coarse = kink_compliance(_mesh(np.linspace(0.0, 100.0, 101)), S, 1.0e-6)
    fine = kink_compliance(_mesh(np.linspace(0.0, 100.0, 201)), S, 1.0e-6)
    places = [0.0, 0.1, 0.25, 0.5, 0.8]
    c1 = np.array([coarse.at(40.0 + p) for p in places])
    c2 = np.array([fine.at(40.0 + 0.5 * p) for p in places])
    assert (c1 > 0).all()
    np.testing.assert_allclose(c1, [coarse.at(57.0 + p) for p in places], rtol=1e-9)  # the same in every element
    np.testing.assert_allclose(c2, 0.5 * c1, rtol=1e-6)
    assert c1.max() - c1.min() > 0.3 * c1.mean()  # it varies with the place in the element


def _one_patch(points: np.ndarray, element: int, S: float, EI: float) -> np.ndarray:
    """The flexibility at one element's freedoms, assembled element by element with scalar lengths."""
    size = 2 * len(points)
    K = np.zeros((size, size))
    for e in range(len(points) - 1):
        h = points[e + 1] - points[e]
        string = (
            S
            / (30 * h)
            * np.array(
                [
                    [36, 3 * h, -36, 3 * h],
                    [3 * h, 4 * h * h, -3 * h, -h * h],
                    [-36, -3 * h, 36, -3 * h],
                    [3 * h, -h * h, -3 * h, 4 * h * h],
                ]
            )
        )
        beam = (
            EI
            / h**3
            * np.array(
                [
                    [12, 6 * h, -12, 6 * h],
                    [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                    [-12, -6 * h, 12, -6 * h],
                    [6 * h, 2 * h * h, -6 * h, 4 * h * h],
                ]
            )
        )
        K[2 * e : 2 * e + 4, 2 * e : 2 * e + 4] += string + beam
    free = [i for i in range(size) if i not in (0, size - 2)]
    inverse = np.zeros((size, size))
    inverse[np.ix_(free, free)] = np.linalg.inv(K[np.ix_(free, free)])
    return inverse[2 * element : 2 * element + 4, 2 * element : 2 * element + 4]


def test_the_table_holds_each_elements_own_patch_on_an_uneven_mesh():
    # The table is built in batches of patches of one shape; every element's entry must be the patch of
    # its own neighbours (PATCH either side, cut at the anchors), here on uneven lengths.
    from mbs_ropeway.kink import PATCH

    x = np.cumsum(np.r_[0.0, 0.5 + 0.2 * np.random.default_rng(5).random(40)])
    S, EI = 196200.0, 100.0
    table = kink_compliance(_mesh(x), S, EI)
    for k in (0, 1, PATCH, 17, len(x) - 3, len(x) - 2):
        lo, hi = max(0, k - PATCH), min(len(x) - 1, k + PATCH + 1)
        np.testing.assert_allclose(table.flexibility[k], _one_patch(x[lo : hi + 1], k - lo, S, EI), rtol=1e-12, atol=0)
        assert table.start[k] == x[k] - x[lo] and table.patch[k] == x[hi] - x[lo]


def _static_cabin_height(overrides: list[str], load: str = "oscillator") -> tuple[float, float]:
    """(cabin's static height, the exact string's) on the bare string with an oscillator (or a "mass") cabin, m."""
    s = load_scenario("bare-string", [f"cabin.load={load}", "cabin.suspension_stiffness=1.0e6", *overrides])
    system, _ = settle(s)
    items = system.cabins[0]
    node = items.cabin if items.cabin is not None else items.carriage
    y = system.mbs.GetNodeOutput(node, exu.OutputVariableType.Position)[1]
    cabin = s.cabins[0]
    x = np.array([cabin.position])
    w, _ = string_static(
        x, s.rope.span, s.rope.tension, s.rope.mass_per_length, G, loads=[(cabin.position, cabin.mass * G)]
    )
    hanging = cabin.mass * G / cabin.suspension_stiffness if load == "oscillator" else 0.0
    return float(y), float(w[0] - hanging)


@pytest.mark.parametrize("load", ["oscillator", "mass"])
def test_the_static_cabin_hangs_from_the_exact_kink(load):
    # 200 elements (0.5 m) on 100 m, 3924 N at 30 m + a place in the element: the cabin's height
    # against the exact string's (less m g / k for the oscillator). Without the compliance it hangs
    # 0.44-0.70 mm high, the height varying by 0.26 mm with its place in the element (the earlier
    # numbers); with it 0.02-0.05 mm low, varying by 0.03 mm (the elastic rope's stretch and the
    # string's order w'^2 terms make the rest). The "mass" cabin on its tie alike.
    places = [0.0, 0.1, 0.25, 0.35]

    def heights(extra):
        return np.array(
            [np.subtract(*_static_cabin_height([f"cabin.position={30.0 + p}", *extra], load)) for p in places]
        )

    with_kink, without = heights([]), heights(["mbs.kink_compliance=false"])
    assert without.min() > 4.0e-4 and np.ptp(without) > 2.0e-4
    assert np.abs(with_kink).max() < 1.0e-4 and np.ptp(with_kink) < 5.0e-5


def test_the_suspension_follows_the_carriage_through_its_elements():
    # Driven at 20 m/s through 0.5 m elements the carriage's place in its element sweeps 40 times a
    # second: the cabin's force on the rope is the series suspension k / (1 + k c) at each step's
    # place times the spring's stretch, to 1 % (the 1 g carriage's inertia), where the start's alone
    # would be 3 % off somewhere.
    s = load_scenario(
        "bare-string",
        ["cabin.load=oscillator", "cabin.suspension_stiffness=1.0e6", "cabin.position=20", "simulation.duration=0.3"],
    )
    run = simulate(s)
    system, _ = settle(s)
    k = s.cabins[0].suspension_stiffness
    stiffness = np.array([suspension(k, system.kink.at(system.rope.reference_of(x))) for x in run.cabin_x])
    stretch = run.rope_w_at_cabin - run.cabin_y
    assert np.max(np.abs(run.cabin_force - stiffness * stretch)) < 1e-2 * np.max(run.cabin_force)
    assert np.max(np.abs(run.cabin_force - stiffness[0] * stretch)) > 3e-2 * np.max(run.cabin_force)
