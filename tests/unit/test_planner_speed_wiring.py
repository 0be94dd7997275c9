"""benchmarks/planner_speed.py's LightDark1D section and the pomdpplanners script it runs (the latter only
where ``benchmarks/.venv-pomdpplanners`` exists: ``python benchmarks/planner_speed.py --setup``)."""
from __future__ import annotations

import json
import subprocess

import pytest

from benchmarks.planner_speed import POMDPPLANNERS_SCRIPT, lightdark_section, pomdpplanners_python


def _result(rate: float, mean: float) -> dict:
    return {"sims_per_second": rate, "mean": mean, "stderr": 0.1}


def test_lightdark_section_ratio_and_means():
    section = lightdark_section(_result(60_000.0, 2.7), _result(20_000.0, 2.6))
    assert section["ratio"] == pytest.approx(3.0)
    assert section["means"] == {"ours": [2.7, 0.1], "pomdpplanners": [2.6, 0.1]}
    assert "pomdpplanners_pomcpow_unfixed" not in section
    with_bug = lightdark_section(_result(60_000.0, 2.7), _result(20_000.0, 2.6), _result(21_000.0, -0.8))
    assert with_bug["pomdpplanners_pomcpow_unfixed"]["mean"] == -0.8


def test_lightdark_section_without_pomdpplanners():
    section = lightdark_section(_result(60_000.0, 2.7), {"error": "could not set up"})
    assert section["ratio"] is None
    assert section["means"]["pomdpplanners"] is None


needs_venv = pytest.mark.skipif(
    not pomdpplanners_python().exists(),
    reason="benchmarks/.venv-pomdpplanners is absent (python benchmarks/planner_speed.py --setup creates it)")

# Every particle of every observation node of a fresh tree, weighted by that node's own observation?
_WEIGHTS_CHECK = """
import math, sys
sys.path.insert(0, "benchmarks")
import numpy as np
import pomdpplanners_lightdark1d as m
from POMDPPlanners.core.belief import WeightedParticleBeliefStateUpdate
args = m.argparse.Namespace(max_depth=50, ucb_c=10.0, k_obs=2.0, alpha_obs=0.05, num_sims=300, rollout="heuristic",
                            unfixed=sys.argv[1] == "unfixed")
m.random.seed(0)
planner = m.make_planner(m.LightDark1D(), args)
ys = 2.0 + 3.0 * np.random.default_rng(0).standard_normal(200)
tree, root = planner._learn_tree(WeightedParticleBeliefStateUpdate([(y, False) for y in ys], [1.0] * 200))
checked = wrong = 0
for node, obs in enumerate(tree.observation):
    belief = tree.belief[node]
    if obs is None or not isinstance(belief, WeightedParticleBeliefStateUpdate) or node == root:
        continue
    for state, weight in zip(belief.particles, belief.weights):
        checked += 1
        wrong += not math.isclose(weight, math.exp(m.log_likelihood(obs, state)), rel_tol=1e-12, abs_tol=1e-300)
print(checked, wrong)
"""


@needs_venv
@pytest.mark.slow
def test_pomdpplanners_fix_weights_by_the_nodes_own_observation():
    python = str(pomdpplanners_python())
    fixed = subprocess.run([python, "-c", _WEIGHTS_CHECK, "fixed"], capture_output=True, text=True, check=True)
    shipped = subprocess.run([python, "-c", _WEIGHTS_CHECK, "unfixed"], capture_output=True, text=True, check=True)
    checked, wrong = map(int, fixed.stdout.split())
    assert checked > 300 and wrong == 0
    checked, wrong = map(int, shipped.stdout.split())
    assert wrong > 0  # as shipped, reused nodes' particles carry the generated observation's weight


@needs_venv
@pytest.mark.slow
def test_pomdpplanners_script_prints_one_json_line():
    proc = subprocess.run([str(pomdpplanners_python()), str(POMDPPLANNERS_SCRIPT), "--episodes", "2", "--num-sims", "50"],
                          capture_output=True, text=True, check=True)
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["episodes"] == 2 and result["sims_per_second"] > 0
    assert result["total_simulations"] == round(result["mean_steps"] * 2) * 50
    assert result["weighting"].startswith("fixed")
