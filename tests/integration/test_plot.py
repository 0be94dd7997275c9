"""The plot stage writes Fig. 2-style pictures and the numbers behind them."""
from __future__ import annotations

import json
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
