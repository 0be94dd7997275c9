"""The plot stage writes Fig. 2-style pictures and the numbers behind them."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from hydra import compose, initialize_config_dir

import pipeline.plot as plot

REPO = Path(__file__).resolve().parents[2]


def test_plot_stage_writes_pictures_and_traces(tmp_path):
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        cfg = compose("plot", overrides=["num_sims=20", "domain.max_steps=3", "updater.n_particles=50",
                                         "solvers=[pomcpow,strug]"])
    plot.run(cfg, tmp_path)
    for name in ("trajectories.png", "uncertainty.png", "config.yaml"):
        assert (tmp_path / name).stat().st_size > 0
    runs = json.loads((tmp_path / "trajectories.json").read_text())
    assert [r["solver"] for r in runs] == ["pomcpow", "strug"]
    for r in runs:
        assert len(r["entropy"]) == len(r["tru"]) == len(r["particles"]) >= 1
        assert len(r["states"]) == len(r["actions"]) + 1
        assert all(len(p) == 40 for p in r["particles"])


def test_plot_stage_runs_from_the_command_line(tmp_path):
    """Regression: run alone, the stage did not register the domain / solver / updater schemas its defaults
    name (in-process tests had them from other imports) and failed before any work."""
    cmd = [sys.executable, "-m", "pipeline.plot", "num_sims=5", "domain.max_steps=2", "updater.n_particles=20",
           "solvers=[pomcpow]", f"hydra.run.dir={tmp_path}"]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert (tmp_path / "trajectories.png").stat().st_size > 0
