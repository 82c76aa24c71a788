"""Dependencies run one way, ``harness -> agents -> baselines -> uavgym`` (docs/ARCHITECTURE.md): no module of
a package imports a package above it, not even inside a function."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ["uavgym", "baselines", "agents", "harness"]
"""Bottom first: each package may import itself and the packages before it."""


def imported_packages(source: str) -> set[str]:
    """The top-level packages that ``source`` imports anywhere (module level, functions, classes, branches)."""
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module.split(".")[0])
    return found


def test_the_scan_sees_imports_inside_functions_and_branches():
    source = "import numpy\ndef f():\n    if True:\n        from agents.policy import load\n    import baselines.x as b\n"
    assert imported_packages(source) == {"numpy", "agents", "baselines"}


@pytest.mark.parametrize("package", LAYERS)
def test_no_package_imports_one_above_it(package):
    above = set(LAYERS[LAYERS.index(package) + 1:])
    offending = [f"{path.relative_to(ROOT)} imports {', '.join(sorted(imported_packages(path.read_text()) & above))}"
                 for path in sorted((ROOT / package).rglob("*.py"))
                 if imported_packages(path.read_text()) & above]
    assert not offending, offending
