"""The dependency arrows of docs/architecture.md: pipeline -> robot -> {planning, perception}; solvers see only the
core; planning and perception never import each other."""
from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PACKAGES = ("planning", "perception", "robot", "pipeline")

# package prefix -> imports it must not make (prefix match on the imported module name)
FORBIDDEN = {
    "planning.core": ("planning.solvers", "planning.domains", "planning.analysis"),
    "planning.solvers": ("planning.domains", "planning.analysis"),
    "planning.domains": ("planning.solvers", "planning.analysis"),
    "planning": ("perception", "robot", "pipeline", "hydra", "omegaconf", "sapien", "torch"),
    "perception": ("planning", "robot", "pipeline", "hydra", "omegaconf"),
    "robot": ("pipeline", "hydra", "omegaconf"),
}


def modules() -> list[tuple[str, Path]]:
    found = []
    for package in PACKAGES:
        for path in sorted((REPO / package).rglob("*.py")):
            name = ".".join(path.relative_to(REPO).with_suffix("").parts)
            found.append((name.removesuffix(".__init__"), path))
    return found


def imported_names(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


@pytest.mark.parametrize("module,path", modules(), ids=[m for m, _ in modules()])
def test_imports_point_one_way(module, path):
    rules = [bad for prefix, bad in FORBIDDEN.items() if module == prefix or module.startswith(prefix + ".")]
    for imported in imported_names(path):
        for bad in (b for rule in rules for b in rule):
            assert not (imported == bad or imported.startswith(bad + ".")), f"{module} imports {imported}"


@pytest.mark.parametrize("module", [m for m, _ in modules() if m.startswith(("planning", "robot", "pipeline"))])
def test_every_planning_and_pipeline_module_imports(module):
    importlib.import_module(module)
