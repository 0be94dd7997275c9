"""The table stage gathers results.json files into the paper's Table I layout (Markdown and CSV)."""
from __future__ import annotations

import csv
import json

import pytest

from pipeline import table


def fake_results(path, domain, solver, mean, stderr, num_sims=1000, episodes=100):
    path.mkdir(parents=True)
    (path / "results.json").write_text(json.dumps({
        "domain": domain, "solver": solver, "episodes": episodes, "seed": 0, "mean": mean,
        "stderr": stderr, "num_sims": num_sims, "max_seconds": None, "returns": [mean] * episodes}))


@pytest.fixture
def two_runs(tmp_path):
    fake_results(tmp_path / "runs" / "a", "lightdark1d", "strug", 3.25, 0.4)
    fake_results(tmp_path / "runs" / "b", "tiger", "pomcp", 5.5, 0.7123)
    return tmp_path


def test_table_layout_markdown_and_csv(two_runs):
    markdown = table.run([str(two_runs / "runs")], two_runs / "out")
    lines = markdown.splitlines()
    assert lines[0] == "| solver | tiger | lightdark1d |"  # columns in Table I order
    assert lines[2].startswith("| pomcp | 5.50 ± 0.71 | — |")  # rows in Table I order: pomcp before strug
    assert lines[3].startswith("| strug | — | 3.25 ± 0.40 |")
    assert "1000 sims per step" in markdown and "Episodes per cell: 100" in markdown
    assert (two_runs / "out" / "table.md").read_text() == markdown
    grid = list(csv.reader(open(two_runs / "out" / "table.csv")))
    assert grid == [["solver", "tiger", "lightdark1d"], ["pomcp", "5.50 ± 0.71", "—"], ["strug", "—", "3.25 ± 0.40"]]
    cells = list(csv.DictReader(open(two_runs / "out" / "table_cells.csv")))
    assert {(c["solver"], c["domain"], float(c["mean"])) for c in cells} == {("pomcp", "tiger", 5.5),
                                                                           ("strug", "lightdark1d", 3.25)}


def test_glob_inputs_and_paper_layout(two_runs):
    markdown = table.run([str(two_runs / "runs" / "*" / "results.json")], two_runs / "out", paper_layout=True)
    header = markdown.splitlines()[0]
    assert header == "| solver | " + " | ".join(table.DOMAIN_ORDER) + " |"
    rows = [line.split(" | ")[0].lstrip("| ") for line in markdown.splitlines()[2:8]]
    assert rows == list(table.SOLVER_ORDER)


def test_differing_budgets_are_shown_per_cell(two_runs):
    fake_results(two_runs / "runs" / "c", "tiger", "pomcpow", 1.0, 0.1, num_sims=50)
    markdown = table.run([str(two_runs / "runs")], two_runs / "out")
    assert "[50 sims]" in markdown and "[1000 sims]" in markdown


def test_cli_reports_bad_input(tmp_path, capsys):
    assert table.main([str(tmp_path / "nothing*"), "--out-dir", str(tmp_path)]) == 2
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "results.json").write_text(json.dumps({"domain": "tiger"}))
    assert table.main([str(tmp_path / "bad"), "--out-dir", str(tmp_path)]) == 2
    assert "missing key(s)" in capsys.readouterr().err
