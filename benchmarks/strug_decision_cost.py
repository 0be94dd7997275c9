"""STRUG decision cost: where one decision's time goes as M (``num_plan_particles``) grows.

    python benchmarks/strug_decision_cost.py                  # M = 10, 20, 40; lightdark1d and tiger
    python benchmarks/strug_decision_cost.py --decisions 5 --m 10 20 40 80
    python benchmarks/strug_decision_cost.py --quick          # 1 decision, M = 10, 20

Prints ONE JSON line. For each domain and M, ``--decisions`` decisions are made from the same fixed belief
(the initial belief, 1000 particles, drawn once from the evaluate stage's ``initial_belief`` stream of
episode 0), each with its own agent stream, and the median of each phase that ``STRUG.plan`` times is
reported in milliseconds:
- ``per_particle_planning``: drawing M root particles and one determinized plan per particle (linear in M);
- ``matrix``: the plan compatibility matrix S, M x M entries x K rollouts (quadratic in M);
- ``search``: the HPW belief-tree search with the TRU bonus (num_sims simulations; each new node's bonus
  evaluates TRU over S, O(M^2) per evaluation, so this phase grows with M too).
``matrix_growth`` is matrix(M) / matrix(M_min) next to the (M / M_min)^2 a quadratic cost predicts.
"""
from __future__ import annotations

import argparse
import json
import platform
import os
import statistics
import time

import numpy as np

from planning.core.simulate import episode_streams  # the evaluate stage's per-episode seeding
from planning.core.belief import ParticleBelief
from planning.domains import make_domain
from planning.solvers.registry import make_solver

PHASES = {
    "per_particle_planning": "seconds_per_particle_planning",
    "matrix": "seconds_matrix",
    "search": "seconds_search",
}


def measure(domain_name: str, ms: list[int], decisions: int, num_sims: int, n_particles: int, seed: int) -> dict:
    """Median phase times (ms) of ``decisions`` STRUG decisions per M, all from one fixed belief."""
    domain = make_domain(domain_name)
    belief = ParticleBelief.from_sampler(
        domain.sample_initial_state, n_particles, episode_streams(seed, 0)["initial_belief"])
    rows = []
    config = None
    for m in ms:
        planner = make_solver("strug", domain, num_sims=num_sims, num_plan_particles=m)
        config = planner.config
        samples = {phase: [] for phase in PHASES}
        totals, actions = [], []
        for d in range(decisions):
            rng = np.random.default_rng(np.random.SeedSequence([seed, m, d]))
            t0 = time.perf_counter()
            action, info = planner.plan(belief, rng)
            totals.append(time.perf_counter() - t0)
            actions.append(list(action))
            for phase, key in PHASES.items():
                samples[phase].append(info[key])
        row = {"M": m, "S_entries": m * m, "plan_executions_in_S": m * m * config.rollouts}
        row.update({f"{phase}_ms": 1e3 * statistics.median(v) for phase, v in samples.items()})
        row["total_ms"] = 1e3 * statistics.median(totals)
        row["search_sims_per_second"] = num_sims / statistics.median(samples["search"])
        row["actions"] = actions
        rows.append(row)
    base = rows[0]
    for row in rows:
        scale = row["M"] / base["M"]
        row["matrix_growth"] = row["matrix_ms"] / base["matrix_ms"] if base["matrix_ms"] > 0 else None
        row["quadratic_prediction"] = scale ** 2
        row["search_growth"] = row["search_ms"] / base["search_ms"] if base["search_ms"] > 0 else None
    return {
        "domain": domain_name,
        "config": {"num_sims": config.num_sims, "rollouts_K": config.rollouts, "beta": config.beta,
                   "hpw": config.hpw, "use_domain_planner": config.use_domain_planner,
                   "planner_sims": config.planner_sims, "observation_samples": config.observation_samples,
                   "rollout": config.rollout, "max_depth": config.max_depth, "n_particles": n_particles},
        "decisions": decisions,
        "rows": rows,
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="STRUG per-decision cost split by phase; prints one JSON line")
    parser.add_argument("--m", type=int, nargs="+", default=None, help="M values (default 10 20 40)")
    parser.add_argument("--domains", nargs="+", default=["lightdark1d", "tiger"])
    parser.add_argument("--decisions", type=int, default=None, help="decisions per M (default 3; --quick 1)")
    parser.add_argument("--num-sims", type=int, default=1000)
    parser.add_argument("--particles", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    ms = args.m or ([10, 20] if args.quick else [10, 20, 40])
    decisions = args.decisions or (1 if args.quick else 3)
    t0 = time.perf_counter()
    results = [measure(d, ms, decisions, args.num_sims, args.particles, args.seed) for d in args.domains]
    print(json.dumps({
        "benchmark": "strug_decision_cost",
        "quick": args.quick,
        "host": {"python": platform.python_version(), "machine": platform.machine(), "cpus": os.cpu_count()},
        "domains": results,
        "wall_seconds": time.perf_counter() - t0,
    }))


if __name__ == "__main__":
    main()
