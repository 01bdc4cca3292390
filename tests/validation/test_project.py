"""Project-level rules: CI runs the README's command; the formulations stay independent."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: What a model package may import from validation: the shared data contract.
CONTRACT = {"validation.scenario", "validation.results", "validation.errors", "validation.cableway_scenario"}


def test_ci_runs_the_readme_test_command_verbatim():
    readme = (ROOT / "README.md").read_text()
    block = re.search(r"Run the tests:\s*```bash\n(.+?)\n```", readme, re.S)
    assert block, "README must show the test command in a bash block after 'Run the tests:'"
    ci = (ROOT / ".ci" / "run").read_text()
    assert block.group(1).strip() in ci


def _imports(package: str) -> set[tuple[str, str]]:
    found = set()
    for path in (ROOT / package).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found |= {(path.name, alias.name) for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module:
                found.add((path.name, node.module))
    return found


def test_models_share_only_the_data_contract():
    for package, other in (("galerkin", "mbs_ropeway"), ("mbs_ropeway", "galerkin")):
        for filename, module in _imports(package):
            assert not module.startswith(other), f"{package}/{filename} imports {module}"
            if module.startswith("validation"):
                assert module in CONTRACT, f"{package}/{filename} imports {module}"
