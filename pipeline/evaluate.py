"""The evaluate stage: run seeded episodes of one solver on one domain and write ``results.json``.

    python -m pipeline.evaluate domain=tiger solver=pomcp episodes=100 seed=0
    python -m pipeline.evaluate domain=lightdark1d solver=pomcpow solver.num_sims=200 hydra.run.dir=/tmp/run
    python -m pipeline.evaluate -m domain=tiger,lightdark1d solver=pomcp,pomcpow episodes=5   # joblib, 2 jobs

Episode i draws from ``SeedSequence([seed, i])``, spawned into three independent streams: the world's
(true initial state and transitions), the agent's (planner and belief updates) and the initial belief's
particles, so the planner can never foresee the world's draws and episode i is the same whatever other
episodes ran. Each finished episode is appended to ``episodes.jsonl`` in the run dir; rerunning the same
config into the same dir (``hydra.run.dir=<dir>``) resumes from there. The run dir then holds
``results.json`` (written atomically) and the resolved ``config.yaml`` it came from.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import hydra
import numpy as np
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from pipeline.builders import ConfigError, Experiment, build_experiment
from pipeline.config_schema import register_configs
from pipeline.files import config_fingerprint, json_line, prepare_run_dir, write_json_atomic
from pipeline.validate import check_at_least
from planning.core.belief import ParticleBelief
from planning.core.simulate import episode_streams, run_episode

RESULTS_FILE = "results.json"
CONFIG_FILE = "config.yaml"
EPISODES_FILE = "episodes.jsonl"
register_configs()


def run_one_episode(experiment: Experiment, seed: int, episode: int) -> dict[str, Any]:
    """Episode ``episode``'s outcome as a JSON-ready record (return, steps, simulations, seconds, depletions)."""
    rngs = episode_streams(seed, episode)
    n_particles = experiment.updater_config.n_particles
    belief = ParticleBelief.from_sampler(experiment.domain.sample_initial_state, n_particles, rngs["initial_belief"])
    result = run_episode(
        experiment.domain,
        experiment.make_planner(),
        experiment.make_updater(),
        belief,
        world_rng=rngs["world"],
        agent_rng=rngs["agent"],
    )
    return {
        "episode": episode,
        "discounted_return": float(result.discounted_return),
        "undiscounted_return": float(result.undiscounted_return),
        "steps": int(result.steps),
        "simulations": int(result.simulations),
        "planning_seconds": float(result.planning_seconds),
        "depletions": int(result.depletions),
    }


def validate(cfg: DictConfig) -> Experiment:
    """Check every setting of ``cfg`` and build the experiment; ``ConfigError`` names the bad field."""
    check_at_least(cfg.episodes, "episodes", 1)
    check_at_least(cfg.seed, "seed", 0)
    return build_experiment(cfg)


def summarize(records: list[dict[str, Any]]) -> dict[str, Any]:
    """Mean and standard error of the discounted returns, with per-episode lists and totals."""
    returns = [r["discounted_return"] for r in records]
    n = len(returns)
    mean = float(np.mean(returns))
    stderr = float(np.std(returns, ddof=1) / math.sqrt(n)) if n > 1 else 0.0
    sims = [r["simulations"] for r in records]
    seconds = [r["planning_seconds"] for r in records]
    total_seconds = float(sum(seconds))
    return {
        "mean": mean,
        "stderr": stderr,
        "returns": returns,
        "undiscounted_returns": [r["undiscounted_return"] for r in records],
        "steps": [r["steps"] for r in records],
        "simulations": sims,
        "planning_seconds": seconds,
        "depletions": [r["depletions"] for r in records],
        "mean_steps": float(np.mean([r["steps"] for r in records])),
        "total_simulations": int(sum(sims)),
        "total_planning_seconds": total_seconds,
        "total_depletions": int(sum(r["depletions"] for r in records)),
        "sims_per_second": float(sum(sims) / total_seconds) if total_seconds > 0 else 0.0,
    }


def run(cfg: DictConfig, output_dir: str | Path | None = None) -> dict[str, Any]:
    """Evaluate ``cfg.solver`` on ``cfg.domain`` for ``cfg.episodes`` episodes; return the results dict.

    With ``output_dir``, also write ``results.json``, ``config.yaml`` and ``episodes.jsonl`` there (and
    resume from an ``episodes.jsonl`` of the same config when ``cfg.resume``). Raises ``ConfigError``
    before any episode runs if a setting is invalid.
    """
    experiment = validate(cfg)
    resolved = OmegaConf.to_container(cfg, resolve=True)
    fingerprint = config_fingerprint(resolved)
    out = Path(output_dir) if output_dir is not None else None
    finished = prepare_run_dir(out, cfg, fingerprint, cfg.resume, CONFIG_FILE, EPISODES_FILE) if out is not None else {}
    log = open(out / EPISODES_FILE, "a") if out is not None else None
    label = f"{experiment.solver_name} on {experiment.domain_name}"
    try:
        with tqdm(total=cfg.episodes, initial=sum(i < cfg.episodes for i in finished), desc=label, unit="ep",
                  disable=not cfg.progress, file=sys.stderr) as bar:
            for episode in range(cfg.episodes):
                if episode in finished:
                    continue
                record = run_one_episode(experiment, cfg.seed, episode)
                finished[episode] = record
                if log is not None:
                    log.write(json_line({**record, "fingerprint": fingerprint}))
                    log.flush()
                bar.update(1)
                done = [finished[i]["discounted_return"] for i in range(episode + 1) if i in finished]
                bar.set_postfix(mean=f"{np.mean(done):.2f}")
    finally:
        if log is not None:
            log.close()
    records = [finished[i] for i in range(cfg.episodes)]
    results = {
        "domain": experiment.domain_name,
        "solver": experiment.solver_name,
        "episodes": int(cfg.episodes),
        "seed": int(cfg.seed),
        "num_sims": resolved["solver"].get("num_sims"),
        "max_seconds": resolved["solver"].get("max_seconds"),
        "n_particles": int(experiment.updater_config.n_particles),
        "discount": float(experiment.domain.info.discount),
        "max_steps": int(experiment.domain.info.max_steps),
        **summarize(records),
        "fingerprint": fingerprint,
        "config": resolved,
    }
    if out is not None:
        write_json_atomic(out / RESULTS_FILE, results)
    return results


@hydra.main(config_path="../conf", config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> dict[str, Any]:
    """CLI entry: run in the Hydra run dir; print a one-line summary, or a readable error and exit 2."""
    from hydra.core.hydra_config import HydraConfig

    output_dir = HydraConfig.get().runtime.output_dir
    try:
        results = run(cfg, output_dir)
    except ConfigError as err:
        print(f"pipeline.evaluate: invalid config: {err}", file=sys.stderr)
        sys.exit(2)
    print(
        f"{results['solver']} on {results['domain']}: {results['mean']:.3f} +- {results['stderr']:.3f} "
        f"over {results['episodes']} episodes ({results['sims_per_second']:.0f} sims/s) -> "
        f"{Path(output_dir) / RESULTS_FILE}"
    )
    return results


if __name__ == "__main__":
    main()
