"""Physical quantities read off an Exudyn system: now (after a static solve)
and as signals of a dynamic run on the output grids (from the sensors)."""

from __future__ import annotations

import math
from typing import Any

import exudyn as exu
import numpy as np

from mbs_ropeway import battery, carriage, geometry, shape
from mbs_ropeway import rope as rope_module
from mbs_ropeway.system import System
from ropeway_spec.errors import SolverError
from ropeway_spec.results import cabin_stack, map_grid

OVT = exu.OutputVariableType
#: Exudyn 1.13.6's static solver returns constraint forces (Lagrange
#: multipliers) with the opposite sign of its dynamic solver; values read
#: after a static solve are multiplied by this to the dynamic convention
#: (tests/mbs_ropeway/test_static.py holds static against t = 0 of a run).
STATIC_SIGN = -1.0


def element_ends(system: System) -> tuple[np.ndarray, np.ndarray]:
    """Absolute [x, y, x', y'] of every element's two nodes now (rope.element_ends)."""
    q = np.array([system.mbs.GetNodeOutput(n, OVT.Coordinates) for n in system.rope.nodes])
    return rope_module.element_ends(q, system.rope)


def sheave_forces(system: System, tower: int | None = None) -> np.ndarray:
    """Force of each sheave on the rope now, N (up, >= 0): the sum of -f_n
    over every segment of every contact of that sheave; every tower's left to right, or tower ``tower``'s."""
    towers = system.towers if tower is None else [system.towers[tower]]
    return np.array(
        [
            sum(-float(np.sum(np.asarray(system.mbs.GetObjectOutput(c, OVT.ForceLocal))[1::2])) for c, _, _ in contacts)
            for items in towers
            for contacts in items.contacts
        ]
    )


def hinge_offsets(system: System) -> np.ndarray:
    """How far right of its hinge (reference x, m) the rope's material lies where its normal passes through
    each sheave's centre now, every tower's sheaves left to right; 0 for a sheave off the rope.

    The rope's normal at the hinge is the bisector of the two straight contact segments meeting there
    (the push of a frictionless sheave on the kink); the material point is the foot of the centre on the
    line along that bisector's tangent, over the rope's stretch there.
    """
    first, second = element_ends(system)
    x_ref, forces, out = system.rope.x_ref, sheave_forces(system), []
    for tower, items in enumerate(system.towers):
        centres = tower_state(system, tower)[1]
        for centre, hinge in zip(centres, items.hinges):
            i = int(np.argmin(np.abs(x_ref - hinge)))  # the hinge's mesh point: end of element i - 1, start of i
            left, right = second[i - 1, :2] - first[i - 1, :2], second[i, :2] - first[i, :2]
            tangent = left / np.linalg.norm(left) + right / np.linalg.norm(right)
            along = float(np.dot(centre[:2] - first[i, :2], tangent / np.linalg.norm(tangent)))
            stretch = (np.linalg.norm(left) + np.linalg.norm(right)) / (x_ref[i + 1] - x_ref[i - 1])
            out.append(along / stretch)
    return np.where(forces != 0.0, np.array(out), 0.0)


def tower_state(system: System, tower: int) -> tuple[np.ndarray, np.ndarray]:
    """Beam angles (rad: the rocker's one, a battery's in beam order, none else) and sheave centres (m) of tower
    ``tower`` now."""
    support, items = system.scenario.towers[tower], system.towers[tower]
    q = [np.asarray(system.mbs.GetNodeOutput(n, OVT.Coordinates)) for n in items.body_nodes]
    if support.type == "battery":
        angles = np.array([c[2] for c in q])
        return angles, battery.centres(support, angles)
    if support.type == "rocker":
        return np.array([float(q[0][2])]), geometry.sheave_centres(support, angle=float(q[0][2]))
    if support.type == "sprung":
        return np.zeros(0), geometry.sheave_centres(support, lift=np.array([c[1] for c in q]))
    return np.zeros(0), geometry.sheave_centres(support)


def support_state(system: System) -> tuple[float, np.ndarray]:
    """Rocker angle (rad: the first beam's over all towers, 0 without) and every sheave centre now, m."""
    states = [tower_state(system, i) for i in range(len(system.towers))]
    angles = [float(a[0]) for a, _ in states if len(a)]
    centres = [c for _, c in states]
    return (angles[0] if angles else 0.0), (np.concatenate(centres) if centres else np.zeros((0, 2)))


def beam_angles(system: System) -> np.ndarray:
    """Angle of every turning beam now (each rocker; a battery's in beam order; tower by tower), rad."""
    angles = [tower_state(system, i)[0] for i in range(len(system.towers))]
    return np.concatenate(angles) if angles else np.zeros(0)


def contact_points(system: System) -> np.ndarray:
    """The sheaves' nominal contact points now (their tops in the frame that carries them), m, every tower's."""
    points = []
    for i, support in enumerate(system.scenario.towers):
        angles, centres = tower_state(system, i)
        if support.type == "battery":
            points.append(battery.tops(support, angles))
        else:
            points.append(geometry.contact_points(support, centres, float(angles[0]) if len(angles) else 0.0))
    return np.concatenate(points) if points else np.zeros((0, 2))


def beam_sensors(system: System) -> list[int]:
    """Indices into the ``support_nodes`` sensors of every turning beam's node, in beam_angles order."""
    out, first = [], 0
    for support, items in zip(system.scenario.towers, system.towers):
        if support.turns:
            out += list(range(first, first + len(items.body_nodes)))
        first += len(items.body_nodes)
    return out


def anchor_forces(system: System) -> dict[str, float]:
    """Horizontal tension and anchor tensions after a static solve, N."""
    rope = system.scenario.rope
    force = {
        k: STATIC_SIGN * float(system.mbs.GetObjectOutput(o, OVT.Force))
        for k, o in system.rope.anchor_constraints.items()
    }
    return anchor_summary(force, rope.tension)


def anchor_summary(force: dict, tension: float) -> dict:
    """Tensions from the anchor constraint forces (dynamic-solver sign);
    works on scalars and arrays."""
    right_x = -force["right_x"] if "right_x" in force else tension
    return {
        "horizontal_tension_left_N": force["left_x"],
        "horizontal_tension_right_N": right_x,
        "anchor_tension_left_N": np.hypot(force["left_x"], force["left_y"]),
        "anchor_tension_right_N": np.hypot(right_x, force["right_y"]),
    }


def cabin_force(joint_force: np.ndarray) -> np.ndarray:
    """Cabin's force on the rope, N, down positive, from the sliding joint's
    force vector (dynamic-solver sign)."""
    return np.asarray(joint_force)[..., 1]


def rope_slope_at(system: System, x: float) -> float:
    """Slope dw/dx of the rope now at ``x`` (numerical, over 1 mm)."""
    ends = element_ends(system)
    rope = system.rope
    w = shape.deflection(ends, rope.lengths, rope.x_ref, np.array([x, x + 1e-3]), rope.chord_slope)
    return float((w[1] - w[0]) / 1e-3)


def sensor_records(system: System) -> dict:
    """Every sensor's stored rows [t, values...] of the last solve."""
    get = system.mbs.GetSensorStoredData

    def walk(item):
        if isinstance(item, dict):
            return {k: walk(v) for k, v in item.items()}
        if isinstance(item, list):
            return [walk(v) for v in item]
        return np.array(get(item))

    return walk(system.sensors)


def _on_grid(records: list[dict], times: np.ndarray) -> list[dict]:
    """Rows of each segment's records at the output times it covers."""
    step = times[1] - times[0] if len(times) > 1 else 1.0
    picked, covered = [], np.zeros(len(times), dtype=bool)
    for record in records:
        t = record["rope_nodes"][0][:, 0]
        index = np.rint(t / step).astype(int)
        on = (
            (np.abs(t - index * step) < 1e-6 * step)
            & (index < len(times))
            & ~covered[np.clip(index, 0, len(times) - 1)]
        )
        rows: dict[int, np.intp] = {}
        for i, row in zip(index[on], np.flatnonzero(on)):
            rows.setdefault(i, row)  # the first row at a time (a restart repeats it)
        keep = np.array(sorted(rows.values()), dtype=int)
        covered[sorted(rows)] = True
        picked.append(_select(record, keep))
    if not covered.all():
        raise SolverError(f"Exudyn stored no sensor data at {np.count_nonzero(~covered)} output times")
    return picked


def _select(item, rows: np.ndarray):
    if isinstance(item, dict):
        return {k: _select(v, rows) for k, v in item.items()}
    if isinstance(item, list):
        return [_select(v, rows) for v in item]
    return item[rows, 1:]


def _join(items: list):
    """Concatenate per-segment sensor values along time."""
    first = items[0]
    if isinstance(first, dict):
        return {k: _join([it[k] for it in items]) for k in first}
    if isinstance(first, list):
        return [_join([it[i] for it in items]) for i in range(len(first))]
    return np.concatenate(items, axis=0)


def dynamic_signals(system: System, records: list[dict], times: np.ndarray, leaves: list[float]) -> dict:
    """The DynamicResult arrays (all but static, wall time and solver); ``leaves``: the time each carriage of
    ``system.cabins`` left the rope, s."""
    scenario = system.scenario
    data = _join(_on_grid(records, times))
    q = np.stack(data["rope_nodes"], axis=1)  # (time, nodes, 4)
    ends = rope_module.element_ends(q, system.rope)
    rope = system.rope
    beams = beam_sensors(system)
    probes = np.asarray(scenario.output.probes, dtype=float)
    x_map = map_grid(scenario)
    signals: dict[str, Any] = {
        "t": times,
        "probe_x": probes,
        "probe_w": shape.deflection(ends, rope.lengths, rope.x_ref, probes, rope.chord_slope)
        if len(probes)
        else np.zeros((len(times), 0)),
        "map_x": x_map,
        "map_w": shape.deflection(ends, rope.lengths, rope.x_ref, x_map, rope.chord_slope),
        "sheave_forces": _sheave_forces(data["contacts"], len(times)),
        "rocker_angle": data["support_nodes"][beams[0]][:, 2] if beams else np.zeros(len(times)),
        "beam_angles": np.column_stack([data["support_nodes"][j][:, 2] for j in beams])
        if beams
        else np.zeros((len(times), 0)),
    }
    vehicle: dict = {}
    if system.carriage is not None:
        cabin, vehicle = carriage.signals(scenario, system.carriage, data["vehicle"])
        signals.update(cabin)
    else:
        signals.update(_all_cabin_signals(system, data, times, leaves))
    anchors = anchor_summary(data["anchors"] | {}, scenario.rope.tension)
    signals["extra"] = {
        k: np.broadcast_to(np.asarray(v, dtype=float).reshape(-1), times.shape).copy() for k, v in anchors.items()
    }
    signals["extra"]["cabin_rope_force_N"] = signals["cabin_force"]
    signals["extra"].update(vehicle)
    return signals


def _sheave_forces(contacts: list, count: int) -> np.ndarray:
    """Per sheave, the sum of -f_n over its contacts' segments, N, shape (time, sheaves)."""
    columns = [sum(-np.sum(c[:, 1::2], axis=1) for c in sheave) for sheave in contacts]
    return np.column_stack(columns) if columns else np.zeros((count, 0))


def _all_cabin_signals(system: System, data: dict, times: np.ndarray, leaves: list[float]) -> dict:
    """Every cabin's signals (:func:`_cabin_signals`): cabin 1's as the four fields, and with several cabins
    all of them as ``cabins`` (ropeway_spec.results.DynamicResult)."""
    on = {items.index: (items, tracked, leave) for items, tracked, leave in zip(system.cabins, data["cabins"], leaves)}
    tracks = []
    for index in range(len(system.scenario.cabins)):
        items, tracked, leave = on.get(index, (None, {}, math.inf))
        tracks.append(_cabin_signals(system, index, items, tracked, times > leave + 1e-9))
    out = dict(tracks[0])
    if len(tracks) > 1:
        out["cabins"] = cabin_stack(tracks)
    return out


def _cabin_signals(system: System, index: int, items, data: dict, gone: np.ndarray) -> dict:
    """Cabin ``index``'s cabin_x, cabin_y, rope_w_at_cabin and cabin_force with the after-leave
    values of the contract (x = L, the rope point the right anchor's height h, no force); ``items``: its
    carriage (None when it was never on the rope), ``data`` its sensors' values."""
    scenario, n = system.scenario, len(gone)
    cabin = scenario.cabins[index]
    span, anchor = scenario.rope.span, scenario.rope.right_height
    # a gone cabin rests at the anchor: the oscillator m g / k below it, the ("mass") others on it
    hanging = 0.0
    if cabin.load == "oscillator":
        hanging = -cabin.mass * scenario.simulation.gravity / cabin.suspension_stiffness
    if items is None:
        x = span if cabin.load != "none" else math.nan
        return {
            "cabin_x": np.full(n, x),
            "cabin_y": np.full(n, anchor + hanging if cabin.load != "none" else 0.0),
            "rope_w_at_cabin": np.full(n, anchor if cabin.load != "none" else 0.0),
            "cabin_force": np.zeros(n),
        }
    x0, y0 = items.x0, _reference_y(system, items)
    carriage = data["carriage"]
    cabin_x = np.where(gone, span, x0 + carriage[:, 0])
    rope_w = np.where(gone, anchor, y0 + carriage[:, 1])
    force = np.where(gone, 0.0, cabin_force(data["joint"]))
    if "cabin" in data:
        cabin_y = np.where(gone, anchor + hanging, y0 + data["cabin"][:, 1])
    else:
        cabin_y = rope_w
    return {"cabin_x": cabin_x, "cabin_y": cabin_y, "rope_w_at_cabin": rope_w, "cabin_force": force}


def _reference_y(system: System, items) -> float:
    """Reference y of a cabin's carriage node (its start height on the rope), m."""
    q = system.mbs.GetNodeOutput(
        items.carriage, exu.OutputVariableType.Coordinates, configuration=exu.ConfigurationType.Reference
    )
    return float(q[1])
