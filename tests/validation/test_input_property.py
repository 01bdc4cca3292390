"""Property-based test of the input boundary: whatever the document or the --set value,
the command ends with exit 0, 1 or 2, never a traceback, and nothing half-written.

Static runs with few modes or elements keep each example fast; the number of
examples is bounded (and the database off, so a run is reproducible).
"""

import json
import math
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ropeway_xcheck.cli import main

#: Real keys (so that many documents get past the first check) and a few unknown ones.
KEYS = {
    "rope": [
        "span",
        "tension",
        "mass_per_length",
        "damping",
        "axial_stiffness",
        "bending_stiffness",
        "right_anchor",
        "colour",
    ],
    "support": [
        "type",
        "contact_stiffness",
        "sheave_radius",
        "sheave_x",
        "sheave_top",
        "spring_stiffness",
        "pivot",
        "half_spacing",
        "axle_height",
        "body_mass",
        "body_inertia",
        "sheave_mass",
    ],
    "cabin": ["load", "mass", "position", "speed", "suspension_stiffness"],
    "simulation": ["duration", "output_step", "gravity"],
    "output": ["probes", "map_points", "static_points"],
    "galerkin": ["modes", "solver", "residual_flexibility", "step"],
    "mbs": ["elements", "step", "integrator"],
    "bogus": ["key"],
}
WORDS = ["none", "fixed", "sprung", "rocker", "force", "mass", "oscillator", "counterweight", "modal", "RK45", ""]

text = st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=12)
integers = st.one_of(st.integers(-3, 300), st.sampled_from([0, 2, 10**6, 10**9, 2**63 - 1, -(2**63)]))
floats = st.one_of(
    st.floats(-1e3, 1e6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, 0.25, 55.0, 196200.0]),
)
scalars = st.one_of(integers, floats, st.booleans(), st.sampled_from(WORDS), text)
values = st.one_of(
    scalars,
    st.lists(st.one_of(integers, floats), max_size=3),
    st.dictionaries(st.sampled_from(["a", "span"]), scalars, max_size=2),
)


def toml_value(value) -> str:
    """A value in TOML syntax."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # TOML has no surrogate-pair escapes
    if isinstance(value, list):
        return "[" + ", ".join(map(toml_value, value)) + "]"
    return "{" + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + "}"


@st.composite
def documents(draw) -> bytes:
    """A TOML document of real and unknown tables and keys with random values, or plain garbage."""
    if draw(st.integers(0, 9)) == 0:
        return draw(st.one_of(st.binary(max_size=40), text.map(str.encode)))
    lines = [f"name = {toml_value(draw(text))}"] if draw(st.booleans()) else []
    for table in draw(st.lists(st.sampled_from(sorted(KEYS)), max_size=4, unique=True)):
        lines.append(f"[{table}]")
        for key in draw(st.lists(st.sampled_from(KEYS[table]), max_size=3, unique=True)):
            lines.append(f"{key} = {toml_value(draw(values))}")
    return "\n".join(lines).encode()


#: Values a user would plausibly set, so that many examples get through to a solve.
PLAUSIBLE = {
    "rope.span": ["80", "100.0"],
    "rope.tension": ["1e5", "196200", "1000"],
    "rope.damping": ["0", "2.5"],
    "cabin.mass": ["200", "800"],
    "cabin.position": ["0", "30", "100"],
    "cabin.speed": ["0", "20", "150"],
    "cabin.load": ["force", "mass", "oscillator", "none"],
    "support.type": ["none", "fixed"],
    "support.sheave_x": ["[40.0, 60.0]", "[50.0]"],
    "support.sheave_top": ["[0.0, 0.5]", "[-0.2]"],
    "output.probes": ["[10.0]", "[]"],
    "output.map_points": ["2", "11"],
    "output.static_points": ["3", "50"],
    "galerkin.solver": ["RK45", "modal"],
    "galerkin.residual_flexibility": ["false"],
}
ALL_KEYS = [f"{t}.{k}" for t, ks in KEYS.items() for k in ks] + ["", "rope", "rope..span"]


def _setting(key: str):
    raw = st.one_of(text, scalars.map(toml_value))
    chosen = st.one_of(st.sampled_from(PLAUSIBLE[key]), raw) if key in PLAUSIBLE else raw
    return chosen.map(lambda value: f"{key}={value}")


overrides = st.lists(st.sampled_from(ALL_KEYS).flatmap(_setting), max_size=3)

FAST = {"galerkin": ["--set", "galerkin.modes=8"], "mbs": ["--set", "mbs.elements=8"]}


def _ends_cleanly(capsys, folder: Path, argv: list[str]) -> None:
    out = folder / "out"
    code = main([*argv, "--static", "--no-figures", "--out", str(out)])  # a traceback would raise here
    err = capsys.readouterr().err
    assert code in (0, 1, 2), code
    assert "Traceback" not in err
    leftovers = [p.name for p in folder.iterdir() if p.name not in ("s.toml", "out")]
    assert leftovers == [], leftovers  # no stage, no half-written file
    if code == 0:
        for name in ("static.json", "summary.json"):
            json.loads((out / name).read_text())  # complete JSON
    else:
        assert not out.exists()
        if code == 2:
            assert len(err.strip().splitlines()) == 1, err


@settings(max_examples=60, deadline=None, database=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(document=documents(), sets=overrides)
def test_random_documents_end_in_0_1_or_2(capsys, document, sets):
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        (folder / "s.toml").write_bytes(document)
        argv = [a for s in sets for a in ("--set", s)]
        _ends_cleanly(capsys, folder, ["galerkin", str(folder / "s.toml"), *argv, *FAST["galerkin"]])


@settings(max_examples=40, deadline=None, database=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(sets=overrides)
def test_random_set_values_end_in_0_1_or_2(capsys, sets):
    with tempfile.TemporaryDirectory() as name:
        argv = [a for s in sets for a in ("--set", s)]
        _ends_cleanly(capsys, Path(name), ["galerkin", "level1", *FAST["galerkin"], *argv])


@settings(max_examples=6, deadline=None, database=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(sets=overrides)
def test_random_set_values_end_in_0_1_or_2_for_the_multibody_model(capsys, sets):
    with tempfile.TemporaryDirectory() as name:
        argv = [a for s in sets for a in ("--set", s)]
        _ends_cleanly(capsys, Path(name), ["mbs", "level1", "--set", "mbs.elements=20", *argv])
