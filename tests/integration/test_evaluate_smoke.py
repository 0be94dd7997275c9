"""Every solver in the registry runs on every domain through the evaluate stage (tiny budgets)."""
from __future__ import annotations

import math
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

import pipeline.evaluate as evaluate
from planning.domains import DOMAINS
from planning.solvers.registry import SOLVERS

REPO = Path(__file__).resolve().parents[2]
MAX_STEPS = 4


@pytest.mark.parametrize("solver", sorted(SOLVERS))
@pytest.mark.parametrize("domain", [pytest.param(d, marks=() if d == "tiger" else pytest.mark.slow)
                                    for d in sorted(DOMAINS)])  # the tiger row in the fast lane
def test_solver_runs_on_domain(domain, solver, tmp_path):
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        cfg = compose("evaluate", overrides=[f"domain={domain}", f"solver={solver}", "episodes=1",
                                             "solver.num_sims=30", "updater.n_particles=100",
                                             f"domain.max_steps={MAX_STEPS}", "progress=false"])
    results = evaluate.run(cfg, tmp_path)
    assert (tmp_path / "results.json").exists()
    assert all(math.isfinite(r) for r in results["returns"])
    assert all(1 <= s <= MAX_STEPS for s in results["steps"])
    assert results["simulations"][0] <= 30 * results["steps"][0]
    assert results["sims_per_second"] >= 0 and results["depletions"][0] >= 0
