"""The plot stage: one seeded episode per solver, drawn as the paper's Fig. 2 plus uncertainty curves.

    python -m pipeline.plot                                   # lightdark2d: pomcpow, entropy_regularized, strug
    python -m pipeline.plot domain=lightdark1d solvers=[pomcpow,strug] episode=3 num_sims=500

Writes into the run dir: ``trajectories.png`` (LightDark2D: walls, goal band, each solver's path and its
belief's particles along it; LightDark1D: position over time), ``uncertainty.png`` (belief entropy and TRU
per decision, each measured the same way for every solver, see ``planning.analysis.uncertainty``),
``trajectories.json`` (the numbers drawn) and ``config.yaml``.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import hydra
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from hydra.core.config_store import ConfigStore  # noqa: E402
from omegaconf import MISSING, DictConfig  # noqa: E402

from pipeline.builders import ConfigError, build_experiment  # noqa: E402
from pipeline.config_schema import register_configs  # noqa: E402
from planning.core.simulate import episode_streams  # noqa: E402
from pipeline.files import write_config, write_json_atomic  # noqa: E402
from planning.analysis.uncertainty import particle_cloud, uncertainty_trace  # noqa: E402
from planning.core.belief import ParticleBelief  # noqa: E402
from planning.core.simulate import run_episode  # noqa: E402
from planning.solvers.registry import SOLVERS, make_solver  # noqa: E402

COLORS = {"pomcp": "tab:gray", "pomcpow": "tab:blue", "entropy_regularized": "tab:orange",
          "active_learning": "tab:purple", "strug": "tab:green", "random": "tab:brown"}


@dataclass
class PlotConfig:
    """The plot stage (``conf/plot.yaml``)."""

    domain: Any = MISSING
    """The domain group (``domain=<name>``)."""
    solver: Any = MISSING
    """Fixed to pomcp; only there so the domain/updater builders can be reused (``solvers`` chooses)."""
    updater: Any = MISSING
    """The belief updater group."""
    paths: Any = MISSING
    """Where data lives."""
    solvers: list[str] = field(default_factory=lambda: ["pomcpow", "entropy_regularized", "strug"])
    """Solvers drawn, each with its defaults plus ``num_sims`` and ``rollout``."""
    num_sims: int = 1000
    """Simulations per decision, the same for every solver."""
    rollout: str = "heuristic"
    """Rollout policy for every tree solver."""
    max_repeat: int = 8
    """Longest repeat-k macro inside every tree solver's search, as the Table I toy experiment sets it."""
    seed: int = 0
    """Root seed; the episode is seeded as pipeline.evaluate seeds episode ``episode``."""
    episode: int = 0
    """Which episode of that seed (the same world for every solver)."""
    particles_drawn: int = 40
    """Belief particles drawn per step in trajectories.png."""


register_configs()  # the domain / solver / updater schemas its defaults name
ConfigStore.instance().store(name="plot_schema", node=PlotConfig)


def run_solver(cfg: DictConfig, experiment, name: str) -> dict[str, Any]:
    """One episode of solver ``name`` with beliefs kept; its path, particles and uncertainty trace."""
    if name not in SOLVERS:
        raise ConfigError(f"solvers: unknown solver {name!r}; valid solvers: {', '.join(sorted(SOLVERS))}")
    rngs = episode_streams(cfg.seed, cfg.episode)
    domain = experiment.domain
    belief = ParticleBelief.from_sampler(domain.sample_initial_state, experiment.updater_config.n_particles,
                                         rngs["initial_belief"])
    overrides = {"num_sims": cfg.num_sims, "rollout": cfg.rollout, "max_repeat": cfg.max_repeat}
    result = run_episode(domain, make_solver(name, domain, **overrides), experiment.make_updater(), belief,
                         world_rng=rngs["world"], agent_rng=rngs["agent"], keep_beliefs=True)
    measure_rng = np.random.default_rng([cfg.seed, cfg.episode, 7])
    trace = uncertainty_trace(domain, result.beliefs, measure_rng)
    return {
        "solver": name,
        "discounted_return": result.discounted_return,
        "states": [list(s) if isinstance(s, tuple) else [s] for s in result.states],
        "actions": [list(a) for a in result.actions],
        "particles": [particle_cloud(b, cfg.particles_drawn, measure_rng).tolist() for b in result.beliefs],
        **trace,
    }


def draw_trajectories(domain_name: str, runs: list[dict], path: Path) -> None:
    """LightDark2D as Fig. 2 (walls, goal band, paths, particles); LightDark1D as position over time."""
    fig, ax = plt.subplots(figsize=(6, 6) if domain_name == "lightdark2d" else (7, 4))
    if domain_name == "lightdark2d":
        ax.axvspan(2.5, 3.5, color="tab:green", alpha=0.15, label="goal band")
        ax.axvspan(9.95, 10.0, color="gold", alpha=0.6, label="walls (observe x / y)")
        ax.axhspan(9.95, 10.0, color="gold", alpha=0.6)
        for run in runs:
            xy = np.array([s[:2] for s in run["states"]])
            color = COLORS.get(run["solver"], None)
            for cloud in run["particles"][:: max(1, len(run["particles"]) // 8)]:
                cloud = np.asarray(cloud)
                ax.scatter(cloud[:, 0], cloud[:, 1], s=3, color=color, alpha=0.15)
            ax.plot(xy[:, 0], xy[:, 1], "-o", ms=3, color=color,
                    label=f"{run['solver']} (return {run['discounted_return']:.2f})")
        ax.set(xlim=(0, 10), ylim=(0, 10), xlabel="x", ylabel="y", aspect="equal")
    else:
        for run in runs:
            y = [s[0] for s in run["states"]]
            ax.plot(range(len(y)), y, "-o", ms=3, color=COLORS.get(run["solver"]),
                    label=f"{run['solver']} (return {run['discounted_return']:.2f})")
        ax.axhspan(-1, 1, color="tab:green", alpha=0.15, label="goal")
        ax.set(xlabel="step", ylabel="true state")
    ax.legend(fontsize=8, loc="best")
    ax.set_title(f"{domain_name}: one episode per solver (same world)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def draw_uncertainty(runs: list[dict], path: Path) -> None:
    """Belief entropy and TRU per decision, one line per solver."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    for run in runs:
        for ax, key in zip(axes, ("entropy", "tru")):
            ax.plot(run[key], "-o", ms=3, color=COLORS.get(run["solver"]), label=run["solver"])
    axes[0].set(xlabel="decision", ylabel="belief entropy (nats, histogram)")
    axes[1].set(xlabel="decision", ylabel="TRU (eq. 6, mean over plans)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run(cfg: DictConfig, output_dir: str | Path) -> dict[str, Any]:
    """Run each solver of ``cfg.solvers`` for one seeded episode and write the pictures into ``output_dir``."""
    experiment = build_experiment(cfg)
    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    runs = [run_solver(cfg, experiment, name) for name in cfg.solvers]
    draw_trajectories(experiment.domain_name, runs, out / "trajectories.png")
    draw_uncertainty(runs, out / "uncertainty.png")
    write_json_atomic(out / "trajectories.json", runs, indent=None)
    write_config(cfg, out, "config.yaml")
    return {"runs": runs, "output_dir": str(out)}


@hydra.main(config_path="../conf", config_name="plot", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from hydra.core.hydra_config import HydraConfig

    output_dir = HydraConfig.get().runtime.output_dir
    try:
        results = run(cfg, output_dir)
    except ConfigError as err:
        print(f"pipeline.plot: invalid config: {err}", file=sys.stderr)
        sys.exit(2)
    for r in results["runs"]:
        print(f"{r['solver']}: return {r['discounted_return']:.3f} in {len(r['actions'])} steps")
    print(f"pictures -> {output_dir}")


if __name__ == "__main__":
    main()
