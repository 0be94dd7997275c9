"""The evaluate stage end to end: run(cfg) through the compose API, resume, the CLI, and a joblib sweep."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hydra import compose, initialize_config_dir

import pipeline.evaluate as evaluate

REPO = Path(__file__).resolve().parents[2]
TINY = ("episodes=2", "solver.num_sims=50", "updater.n_particles=100", "progress=false")
REQUIRED = ("domain", "solver", "episodes", "seed", "mean", "stderr", "returns", "steps", "simulations",
            "planning_seconds", "sims_per_second", "depletions", "config")


def compose_evaluate(*overrides: str):
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        return compose("evaluate", overrides=[*TINY, *overrides])


def cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, "-m", "pipeline.evaluate", *args], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=timeout)


def test_run_writes_results_with_required_keys(tmp_path):
    results = evaluate.run(compose_evaluate("domain=tiger", "solver=pomcp", "seed=7"), tmp_path)
    on_disk = json.loads((tmp_path / "results.json").read_text())
    assert on_disk == json.loads(json.dumps(results))
    for key in REQUIRED:
        assert key in on_disk, key
    assert (on_disk["domain"], on_disk["solver"], on_disk["episodes"], on_disk["seed"]) == ("tiger", "pomcp", 2, 7)
    assert len(on_disk["returns"]) == len(on_disk["steps"]) == 2
    assert math.isclose(on_disk["mean"], sum(on_disk["returns"]) / 2)
    assert all(s == 50 * n for s, n in zip(on_disk["simulations"], on_disk["steps"]))
    assert on_disk["config"]["solver"]["num_sims"] == 50 and on_disk["num_sims"] == 50
    assert yaml.safe_load((tmp_path / "config.yaml").read_text()) == on_disk["config"]
    assert not list(tmp_path.glob(".*.tmp.*")), "atomic writes leave no temp files"


def test_killed_run_resumes_from_episodes_log(tmp_path):
    cfg3 = compose_evaluate("domain=lightdark1d", "solver=pomcpow", "episodes=3", "domain.max_steps=5")
    fresh = evaluate.run(cfg3, tmp_path / "fresh")
    evaluate.run(compose_evaluate("domain=lightdark1d", "solver=pomcpow", "domain.max_steps=5"), tmp_path / "r")
    with open(tmp_path / "r" / "episodes.jsonl", "a") as log:
        log.write('{"episode": 2, "discounted_ret')  # a job killed mid-write
    first_two = [json.loads(line) for line in (tmp_path / "r" / "episodes.jsonl").read_text().splitlines()[:2]]
    resumed = evaluate.run(cfg3, tmp_path / "r")
    assert resumed["returns"] == fresh["returns"]
    # The first two episodes were read back, not rerun: their timings are the recorded ones.
    assert resumed["planning_seconds"][:2] == [r["planning_seconds"] for r in first_two]
    lines = (tmp_path / "r" / "episodes.jsonl").read_text().splitlines()
    assert [json.loads(line)["episode"] for line in lines] == [0, 1, 2], "the torn line is gone"


def test_changed_config_does_not_resume_stale_episodes(tmp_path):
    evaluate.run(compose_evaluate("domain=tiger", "solver=pomcp", "solver.num_sims=20"), tmp_path)
    again = evaluate.run(compose_evaluate("domain=tiger", "solver=pomcp", "solver.num_sims=30"), tmp_path)
    assert all(s == 30 * n for s, n in zip(again["simulations"], again["steps"]))


@pytest.mark.slow
def test_cli_run_into_given_run_dir(tmp_path):
    out = tmp_path / "run"
    proc = cli("domain=extended_tiger", "solver=pomcp", *TINY, "seed=3", f"hydra.run.dir={out}")
    assert proc.returncode == 0, proc.stderr
    results = json.loads((out / "results.json").read_text())
    assert results["domain"] == "extended_tiger" and results["seed"] == 3
    assert (out / "config.yaml").exists()


@pytest.mark.slow
def test_cli_bad_input_is_one_readable_line(tmp_path):
    proc = cli("solver.num_sims=-5", f"hydra.run.dir={tmp_path}")
    assert proc.returncode == 2
    assert "solver.num_sims" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "results.json").exists()


@pytest.mark.slow
def test_joblib_sweep_runs_every_point(tmp_path):
    proc = cli("-m", "domain=tiger", "solver=random,pomcp", *TINY, f"hydra.sweep.dir={tmp_path}", timeout=180)
    assert proc.returncode == 0, proc.stderr
    found = {(r["domain"], r["solver"]) for r in map(json.loads, map(Path.read_text, tmp_path.rglob("results.json")))}
    assert found == {("tiger", "random"), ("tiger", "pomcp")}
