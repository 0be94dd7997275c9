"""Every ``experiment=<name>`` the docs, configs, scripts and stage docstrings name is in conf/experiment/."""
from __future__ import annotations

import ast
import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
NAME = re.compile(r"experiment=([\w,]+)")


def _docstrings(path: Path) -> str:
    nodes = [n for n in ast.walk(ast.parse(path.read_text()))
             if isinstance(n, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))]
    return "\n".join(ast.get_docstring(n) or "" for n in nodes)


def named_experiments() -> dict[str, set[str]]:
    """Per source file, the experiment names it uses; a name the same text shows failing
    (``Could not find 'experiment/<name>'``, docs/failures.md's typo example) is left out."""
    texts = {p: p.read_text() for pattern in ("README.md", "docs/*.md", "conf/**/*.yaml", "scripts/*.sh")
             for p in REPO.glob(pattern)}
    texts |= {p: _docstrings(p) for p in (REPO / "pipeline").glob("*.py")}
    found = {}
    for path, text in texts.items():
        names = {n for m in NAME.findall(text) for n in m.split(",") if n}
        names -= {n for n in names if f"Could not find 'experiment/{n}'" in text}
        if names:
            found[str(path.relative_to(REPO))] = names
    return found


def test_every_named_experiment_exists():
    known = {p.stem for p in (REPO / "conf" / "experiment").glob("*.yaml")}
    found = named_experiments()
    assert {"table1_toy", "table1_robot", "run_full"} <= set().union(*found.values())  # the scan sees them
    missing = {path: sorted(names - known) for path, names in found.items() if names - known}
    assert not missing, f"experiment names without a conf/experiment/<name>.yaml: {missing}"
