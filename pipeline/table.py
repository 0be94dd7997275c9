"""The table stage: gather evaluate runs' ``results.json`` into the layout of the paper's Table I.

    python -m pipeline.table data/sweeps/evaluate/2026-01-01_12-00-00
    python -m pipeline.table 'data/runs/evaluate/*' --out-dir data/tables/toy

Rows are solvers (random, pomcp, pomcpow, entropy_regularized, active_learning, strug, then any others),
columns domains (tiger, extended_tiger, lightdark1d, lightdark2d, shelf, open_drawer, open_door, then
others); each cell is the mean discounted return +- its standard error. Only rows and columns with results
are shown unless ``--paper-layout``. Writes ``table.md`` (with the budget), ``table.csv`` (the same grid)
and ``table_cells.csv`` (one row per cell with its numbers and source) and prints the Markdown.

This stage reads only files named on its command line, so it takes plain ``argparse`` arguments (a list
of paths or globs) rather than a Hydra config: ``inputs=[...]`` overrides would only make it harder to use.
"""
from __future__ import annotations

import argparse
import csv
import glob
import io
import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from pipeline.hydra_setup import REPO_ROOT
from robot.tasks import TASKS

SOLVER_ORDER = ("random", "pomcp", "pomcpow", "entropy_regularized", "active_learning", "strug")
DOMAIN_ORDER = ("tiger", "extended_tiger", "lightdark1d", "lightdark2d") + tuple(TASKS)
"""Table I's columns: the toy domains, then the manipulation tasks in registry order."""
DEFAULT_OUT_DIR = REPO_ROOT / "data" / "tables"
RESULTS_FILE = "results.json"
_REQUIRED = ("domain", "solver", "episodes", "mean", "stderr")


@dataclass(frozen=True)
class Cell:
    """One (solver, domain) result."""

    solver: str
    domain: str
    mean: float
    stderr: float
    episodes: int
    num_sims: int | None
    max_seconds: float | None
    source: Path

    @property
    def budget(self) -> str:
        """The per-step planning budget, e.g. '1000 sims' or '1000 sims / 0.5 s'."""
        parts = [f"{self.num_sims} sims"] if self.num_sims is not None else []
        parts += [f"{self.max_seconds:g} s"] if self.max_seconds is not None else []
        return " / ".join(parts) or "no budget"


def find_results(inputs: Sequence[str]) -> list[Path]:
    """Every ``results.json`` named by ``inputs``: files, directories (searched recursively) or globs."""
    found: list[Path] = []
    for item in inputs:
        matches = sorted(glob.glob(item, recursive=True)) if glob.has_magic(item) else [item]
        if not matches:
            raise FileNotFoundError(f"{item!r} matches no file or directory")
        for match in map(Path, matches):
            if match.is_dir():
                found.extend(sorted(match.rglob(RESULTS_FILE)))
            elif match.is_file():
                found.append(match)
            else:
                raise FileNotFoundError(f"{match} is neither a file nor a directory")
    unique = list(dict.fromkeys(p.resolve() for p in found))
    if not unique:
        raise FileNotFoundError(f"no {RESULTS_FILE} under {', '.join(inputs)}")
    return unique


def load_cell(path: Path) -> Cell:
    """The cell of one ``results.json``; a file without the evaluate stage's keys fails naming the key."""
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not valid JSON ({err})") from err
    missing = [k for k in _REQUIRED if k not in data]
    if missing:
        raise ValueError(f"{path}: missing key(s) {missing}; expected an evaluate stage results.json")
    return Cell(data["solver"], data["domain"], float(data["mean"]), float(data["stderr"]),
                int(data["episodes"]), data.get("num_sims"), data.get("max_seconds"), path)


def collect(paths: Sequence[Path]) -> dict[tuple[str, str], Cell]:
    """Cells by (solver, domain); of several runs of one pair the most episodes win, then the newest file."""
    cells: dict[tuple[str, str], Cell] = {}
    for path in paths:
        cell = load_cell(path)
        key = (cell.solver, cell.domain)
        old = cells.get(key)
        if old is not None:
            winner = max(old, cell, key=lambda c: (c.episodes, c.source.stat().st_mtime))
            print(f"table: two results for {cell.solver} on {cell.domain}; keeping {winner.source}", file=sys.stderr)
            cell = winner
        cells[key] = cell
    return cells


def _ordered(present: set[str], order: Sequence[str], full: bool) -> list[str]:
    known = [n for n in order if full or n in present]
    return known + sorted(present - set(order))


def _budget_note(cells: dict[tuple[str, str], Cell]) -> tuple[str, bool]:
    """A sentence stating the per-step budget, and whether cells differ (then each cell shows its own)."""
    budgets = {c.budget for c in cells.values() if c.solver != "random"}
    if len(budgets) <= 1:
        text = f"{next(iter(budgets))} per step for every planner" if budgets else "no planner in the table"
        return f"Budget: {text} (random plans nothing).", False
    return "Budget: differs between cells; each cell shows its per-step budget in [brackets].", True


def format_cell(cell: Cell | None, show_budget: bool) -> str:
    if cell is None:
        return "—"
    text = f"{cell.mean:.2f} ± {cell.stderr:.2f}"
    if show_budget and cell.solver != "random":
        text += f" [{cell.budget}]"
    return text


def build_grid(cells: dict[tuple[str, str], Cell], paper_layout: bool = False) -> tuple[list[str], list[list[str]], str]:
    """(header, rows, note): the Table I grid of formatted cells and the budget/episode sentence."""
    solvers = _ordered({s for s, _ in cells}, SOLVER_ORDER, paper_layout)
    domains = _ordered({d for _, d in cells}, DOMAIN_ORDER, paper_layout)
    note, per_cell = _budget_note(cells)
    episodes = sorted({c.episodes for c in cells.values()})
    note += f" Episodes per cell: {', '.join(map(str, episodes))}. Cells: mean discounted return ± standard error."
    header = ["solver", *domains]
    rows = [[s, *(format_cell(cells.get((s, d)), per_cell) for d in domains)] for s in solvers]
    return header, rows, note


def to_markdown(header: list[str], rows: list[list[str]], note: str) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + f"\n\n{note}\n"


def _csv_text(header: list[str], rows: list[list]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buf.getvalue()


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp.{os.getpid()}")
    tmp.write_text(text)
    os.replace(tmp, path)


def run(inputs: Sequence[str], out_dir: str | Path = DEFAULT_OUT_DIR, paper_layout: bool = False) -> str:
    """Gather the results named by ``inputs``, write table.md / table.csv / table_cells.csv; return the Markdown."""
    cells = collect(find_results(inputs))
    header, rows, note = build_grid(cells, paper_layout)
    markdown = to_markdown(header, rows, note)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    _write_atomic(out / "table.md", markdown)
    _write_atomic(out / "table.csv", _csv_text(header, rows))
    long_rows = [[c.solver, c.domain, c.mean, c.stderr, c.episodes, c.num_sims, c.max_seconds, str(c.source)]
                 for c in sorted(cells.values(), key=lambda c: (c.solver, c.domain))]
    _write_atomic(out / "table_cells.csv",
                  _csv_text(["solver", "domain", "mean", "stderr", "episodes", "num_sims", "max_seconds", "source"], long_rows))
    return markdown


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m pipeline.table", description=__doc__.split("\n\n")[0])
    parser.add_argument("inputs", nargs="+", help="results.json files, run/sweep directories, or globs")
    parser.add_argument("--out-dir", default=str(DEFAULT_OUT_DIR), help="where table.md/.csv go (default: %(default)s)")
    parser.add_argument("--paper-layout", action="store_true", help="show every Table I row and column, '—' where empty")
    args = parser.parse_args(argv)
    try:
        markdown = run(args.inputs, args.out_dir, args.paper_layout)
    except (FileNotFoundError, ValueError) as err:
        print(f"pipeline.table: {err}", file=sys.stderr)
        return 2
    print(markdown, end="")
    print(f"written to {Path(args.out_dir) / 'table.md'} and table.csv", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
