"""How the multibody rollers push the rope on the built-in line: along the line from each roller's centre to
the nearest point of each contact segment, which is not the rope's normal where that point is the hinge node."""

import exudyn as exu
import numpy as np

from mbs_ropeway import signals
from mbs_ropeway.static import equilibrate
from mbs_ropeway.system import build
from ropeway_spec.scenario import load_scenario

OVT = exu.OutputVariableType


def _pushes(system, tower: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per roller of ``tower``: its push on the rope (N, [x, y]) along centre -> nearest segment point, the same
    with each segment's own normal, and how far (m, along the rope) its touching point lies right of its hinge."""
    first, second = signals.element_ends(system)
    x_ref, items = system.rope.x_ref, system.towers[tower]
    _, centres = signals.tower_state(system, tower)
    radial, normal, offset = [], [], []
    for centre, contacts in zip(centres, items.contacts):
        f_radial, f_normal, beside = np.zeros(2), np.zeros(2), 0.0
        for contact, _, element in contacts:
            force = -float(np.sum(np.asarray(system.mbs.GetObjectOutput(contact, OVT.ForceLocal))[1::2]))
            if force == 0.0:
                continue
            p0, seg = first[element, :2], second[element, :2] - first[element, :2]
            rho = float(np.clip(np.dot(seg, centre[:2] - p0) / np.dot(seg, seg), 0.0, 1.0))
            out = p0 + rho * seg - centre[:2]
            f_radial += force * out / np.linalg.norm(out)
            f_normal += force * np.array([-seg[1], seg[0]]) / np.linalg.norm(seg)
            length = x_ref[element + 1] - x_ref[element]
            beside += rho * length if rho < 0.5 else -(1.0 - rho) * length  # the element right or left of the hinge
        radial.append(f_radial)
        normal.append(f_normal)
        offset.append(beside)
    return np.array(radial), np.array(normal), np.array(offset)


def test_the_line_rollers_push_from_their_centres_not_normal_to_the_rope():
    # Each tower's pivot carries exactly the sum of the centre-to-nearest-point pushes (to 1e-9), not the
    # segments' normal pushes, whose horizontal sum is 11-18 % smaller (2945, 2368, 1590 N against 3315, 2680,
    # 1928 N). Settled, the hinges lie up to 42 mm left of their rollers' touching points (one 4 mm right; the
    # beams turned apart from their common start angle, the rope stretched by its tension's changes): there
    # the left segment's nearest point is the hinge node and its push leans downhill of the rope's normal. The
    # rope's horizontal tension steps across each tower by the pivot's horizontal force, so the multibody
    # cable is not frictionless over these rollers (validation.exact.stepped_towers_statics is; README "The
    # line"). This holds the present contact as measured: with every hinge on its touching point the excess
    # vanishes, and this test is to be turned round.
    s = load_scenario("line")
    system = build(s)
    equilibrate(system)
    for tower in range(len(s.towers)):
        radial, normal, offset = _pushes(system, tower)
        joint = signals.STATIC_SIGN * np.asarray(system.mbs.GetObjectOutput(system.towers[tower].joint, OVT.Force))
        weight = s.simulation.gravity * (sum(lv.mass * 2**k for k, lv in enumerate(s.towers[tower].level)))
        weight += s.simulation.gravity * s.towers[tower].sheave_mass * len(radial)
        np.testing.assert_allclose(-radial.sum(axis=0), joint[:2] + [0.0, weight], rtol=1e-9, atol=1e-6)
        excess = radial[:, 0].sum() / normal[:, 0].sum() - 1.0
        assert 0.08 < excess < 0.25, excess
        assert np.all(offset > -0.006) and 0.02 < offset.max() < 0.05, offset
