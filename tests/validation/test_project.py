"""Project-level rules: CI runs the README's command; the imports go one way.

Floors, bottom up: the contract (ropeway_spec) imports nothing else of the
project; each formulation (galerkin, mbs_ropeway, cableway.ode, cableway.mbs)
imports only the contract and its own package (the cable way's two also its
shared params and result); validation (comparison, report) never imports the
application above it; nothing imports the application (ropeway_xcheck).
"""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PROJECT = ("ropeway_spec", "galerkin", "mbs_ropeway", "cableway", "validation", "studies", "ropeway_xcheck")
#: The cable way's system-wide modules, shared by its two formulations.
CABLEWAY_SHARED = ("cableway.params", "cableway.result", "cableway.family")
#: What each formulation module may import from the project.
FORMULATIONS = {
    "galerkin": ("ropeway_spec", "galerkin"),
    "mbs_ropeway": ("ropeway_spec", "mbs_ropeway"),
    "cableway/ode.py": ("ropeway_spec", *CABLEWAY_SHARED),
    "cableway/mbs.py": ("ropeway_spec", *CABLEWAY_SHARED),
    "cableway/params.py": ("ropeway_spec",),
    "cableway/result.py": ("ropeway_spec",),
    "cableway/family.py": ("ropeway_spec",),
}


def test_ci_runs_the_readme_test_command_verbatim():
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"Run the tests:\s*```bash\n(.+?)\n```", readme, re.S)
    assert block, "README must show the test command in a bash block after 'Run the tests:'"
    ci = (ROOT / ".ci" / "run").read_text()
    assert block.group(1).strip() in ci
    # lint and type check before the tests
    lines = [line.strip() for line in ci.splitlines()]
    lint = next(i for i, line in enumerate(lines) if "ruff check" in line and "mypy" in line)
    tests = next(i for i, line in enumerate(lines) if block.group(1).strip() in line)
    assert lint < tests
    # then the slow tests (the reference validation must pass every check), never skipped silently
    assert any(line.endswith("pytest -m slow") for line in lines[tests + 1 :])


def _imports(place: str) -> set[tuple[str, str]]:
    """(file, imported module) of every project import in a package folder or a file."""
    path = ROOT / place
    files = sorted(path.rglob("*.py")) if path.is_dir() else [path]
    found = set()
    for file in files:
        for node in ast.walk(ast.parse(file.read_text())):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module]
                if isinstance(node, ast.ImportFrom) and node.module
                else []
            )
            found |= {(file.relative_to(ROOT).as_posix(), n) for n in names if n.split(".")[0] in PROJECT}
    return found


def _allowed(module: str, prefixes: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in prefixes)


def test_the_contract_imports_nothing_above_it():
    bad = [(f, m) for f, m in _imports("ropeway_spec") if not _allowed(m, ("ropeway_spec",))]
    assert not bad, bad


def test_each_formulation_imports_only_the_contract_and_its_own():
    for place, allowed in FORMULATIONS.items():
        bad = [(f, m) for f, m in _imports(place) if not _allowed(m, allowed)]
        assert not bad, f"{place} may import only {allowed}: {bad}"


def test_validation_never_imports_the_application_or_a_system_above_it():
    bad = [(f, m) for f, m in _imports("validation") if _allowed(m, ("ropeway_xcheck", "cableway", "studies"))]
    assert not bad, bad


def test_nothing_imports_the_application():
    for place in PROJECT[:-1]:
        bad = [(f, m) for f, m in _imports(place) if _allowed(m, ("ropeway_xcheck",))]
        assert not bad, bad


def test_the_architecture_test_fails_on_a_model_importing_comparison_code(tmp_path, monkeypatch):
    # The rule is not vacuous: a formulation file that imports validation is caught.
    fake = tmp_path / "galerkin"
    fake.mkdir()
    (fake / "bad.py").write_text("from validation.metrics import relative_error\n")
    monkeypatch.setitem(globals(), "ROOT", tmp_path)
    bad = [(f, m) for f, m in _imports("galerkin") if not _allowed(m, FORMULATIONS["galerkin"])]
    assert bad == [("galerkin/bad.py", "validation.metrics")]


def test_every_family_settings_table_names_its_solvers_as_its_integrator_table_does():
    from galerkin import integrators as galerkin_integrators
    from galerkin import settings as galerkin_settings
    from mbs_ropeway import integrators as mbs_integrators
    from mbs_ropeway import settings as mbs_settings

    assert set(galerkin_settings.SOLVERS) == set(galerkin_integrators.INTEGRATORS)
    assert set(mbs_settings.INTEGRATORS) == set(mbs_integrators.INTEGRATORS)
