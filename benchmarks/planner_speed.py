"""Planner speed: simulations per second and mean discounted return, against peer planners run in the same invocation.

    python benchmarks/planner_speed.py                 # 100 tiger + 100 lightdark1d episodes (~2-3 min)
    python benchmarks/planner_speed.py --quick         # 20 + 10 episodes, a smoke check
    python benchmarks/planner_speed.py --setup         # only create benchmarks/.venv-pomdp_py and .venv-pomdpplanners

Prints ONE JSON line with
(a) our POMCP on the terminating Tiger (1000 simulations a step, episodes run by ``run_episode`` with the
    evaluate stage's seeding) next to pomdp_py's POMCP on the same Tiger, run in the same invocation as a
    subprocess in its own venv (``benchmarks/pomdp_py_tiger.py``); ``ratio`` = ours / pomdp_py sims/s;
(b) our POMCPOW on LightDark1D at 1000 simulations a step next to pomdpplanners 0.6.0's POMCPOW on the
    same LightDark1D with matched hyperparameters and its observation-weighting bug fixed, run in the same
    invocation in its own venv (``benchmarks/pomdpplanners_lightdark1d.py``); ``ratio`` = ours / theirs.
sims/s = total simulations / total seconds inside ``plan()``; mean +- standard error over episodes.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from planning.core.simulate import episode_streams  # the evaluate stage's per-episode seeding
from planning.core.belief import ParticleBelief
from planning.core.simulate import run_episode
from planning.core.updater import ParticleFilter, ParticleFilterConfig
from planning.domains import make_domain
from planning.domains.exact import exact_value, threshold_policy_value
from planning.solvers.registry import make_solver

ROOT = Path(__file__).resolve().parents[1]
POMDP_PY_VENV = ROOT / "benchmarks" / ".venv-pomdp_py"
POMDP_PY_SCRIPT = ROOT / "benchmarks" / "pomdp_py_tiger.py"
POMDP_PY_VERSION = "1.3.5.1"
POMDPPLANNERS_VENV = ROOT / "benchmarks" / ".venv-pomdpplanners"
POMDPPLANNERS_SCRIPT = ROOT / "benchmarks" / "pomdpplanners_lightdark1d.py"
POMDPPLANNERS_VERSION = "0.6.0"

TARGETS = {"tiger_ratio_min": 2.0, "lightdark1d_ratio_min": 2.0, "lightdark1d_mean_min": 2.72}


def pomdp_py_python() -> Path:
    return POMDP_PY_VENV / "bin" / "python"


def pomdpplanners_python() -> Path:
    return POMDPPLANNERS_VENV / "bin" / "python"


def _make_venv(venv: Path) -> None:
    base = f"python{sys.version_info.major}.{sys.version_info.minor}"
    interpreter = base if _which(base) else sys.executable
    subprocess.run([interpreter, "-m", "venv", str(venv)], check=True)


def setup_pomdp_py_venv(quiet: bool = True) -> Path:
    """Create ``benchmarks/.venv-pomdp_py`` with pomdp-py (pinned, else the newest) if it is missing.

    A separate venv so pomdp_py never becomes a dependency of the project. Returns its python.
    """
    python = pomdp_py_python()
    check = [str(python), "-c", "import pomdp_py"]
    if python.exists() and subprocess.run(check, capture_output=True).returncode == 0:
        return python
    _make_venv(POMDP_PY_VENV)
    pip = [str(python), "-m", "pip", "install", *(["-q"] if quiet else [])]
    out = subprocess.DEVNULL if quiet else None
    if subprocess.run([*pip, f"pomdp-py=={POMDP_PY_VERSION}"], stdout=out).returncode != 0:
        print(f"pomdp-py=={POMDP_PY_VERSION} not installable; trying the newest pomdp-py", file=sys.stderr)
        subprocess.run([*pip, "pomdp-py"], stdout=out, check=True)
    subprocess.run(check, check=True)
    return python


def setup_pomdpplanners_venv(quiet: bool = True) -> Path:
    """Create ``benchmarks/.venv-pomdpplanners`` with pomdpplanners 0.6.0 (pinned: the weighting fix in
    pomdpplanners_lightdark1d.py patches that version's code) if it is missing. Returns its python.

    A separate venv so pomdpplanners never becomes a dependency of the project (the install builds its
    C++ extension and pulls ray, mlflow, ...: several minutes the first time).
    """
    python = pomdpplanners_python()
    check = [str(python), "-c", "import POMDPPlanners.planners.mcts_planners.pomcpow"]
    if python.exists() and subprocess.run(check, capture_output=True).returncode == 0:
        return python
    _make_venv(POMDPPLANNERS_VENV)
    pip = [str(python), "-m", "pip", "install", *(["-q"] if quiet else [])]
    subprocess.run([*pip, f"pomdpplanners=={POMDPPLANNERS_VERSION}"],
                   stdout=subprocess.DEVNULL if quiet else None, check=True)
    subprocess.run(check, check=True)
    return python


def _which(name: str) -> bool:
    return any(os.access(Path(d) / name, os.X_OK) for d in os.environ.get("PATH", "").split(os.pathsep) if d)


def _mean_se(values: list[float]) -> tuple[float, float]:
    a = np.asarray(values, dtype=float)
    return float(a.mean()), float(a.std(ddof=1) / math.sqrt(len(a))) if len(a) > 1 else 0.0


# POMCPOW on LightDark1D: the heuristic rollout (the plan for a known state) with a smaller exploration
# constant and narrower observation widening, chosen on 200 episodes of seed 0 (see README); the solver's
# library defaults (ucb_c = reward range 20, random rollout, k_obs=4, alpha_obs=0.1) scored 1.69 +- 0.67.
LIGHTDARK_POMCPOW = {"ucb_c": 10.0, "rollout": "heuristic", "k_obs": 2.0, "alpha_obs": 0.05}


def run_ours(domain_name: str, solver_name: str, episodes: int, num_sims: int, n_particles: int,
             seed: int, **overrides) -> dict:
    """``episodes`` episodes of our solver, seeded exactly as ``pipeline.evaluate`` seeds episode i."""
    domain = make_domain(domain_name)
    updater_config = ParticleFilterConfig(n_particles=n_particles)
    returns, sims, seconds, steps = [], 0, 0.0, []
    planner = None
    t0 = time.perf_counter()
    for i in range(episodes):
        rngs = episode_streams(seed, i)
        belief = ParticleBelief.from_sampler(domain.sample_initial_state, n_particles, rngs["initial_belief"])
        planner = make_solver(solver_name, domain, num_sims=num_sims, **overrides)
        result = run_episode(domain, planner, ParticleFilter(domain, updater_config), belief,
                             world_rng=rngs["world"], agent_rng=rngs["agent"])
        returns.append(result.discounted_return)
        sims += result.simulations
        seconds += result.planning_seconds
        steps.append(result.steps)
    mean, se = _mean_se(returns)
    cfg = planner.config
    config = {"num_sims": cfg.num_sims, "ucb_c": planner.c, "ucb_c_field": cfg.ucb_c, "rollout": cfg.rollout,
              "max_depth": cfg.max_depth, "n_particles": n_particles}
    if solver_name == "pomcpow":
        config.update(k_action=cfg.k_action, alpha_action=cfg.alpha_action, k_obs=cfg.k_obs,
                      alpha_obs=cfg.alpha_obs)
    return {
        "solver": solver_name, "domain": domain_name, "episodes": episodes, "seed": seed, "config": config,
        "mean": mean, "stderr": se, "mean_steps": float(np.mean(steps)),
        "total_simulations": sims, "total_planning_seconds": seconds,
        "sims_per_second": sims / seconds if seconds > 0 else 0.0,
        "wall_seconds": time.perf_counter() - t0,
    }


def run_pomdp_py(episodes: int, num_sims: int, ucb_c: float, max_depth: int, n_particles: int, seed: int) -> dict:
    """pomdp_py's POMCP on the same Tiger, in its own venv; its JSON line, or an ``error``."""
    try:
        python = setup_pomdp_py_venv()
    except (subprocess.CalledProcessError, OSError) as err:
        return {"error": f"could not set up {POMDP_PY_VENV}: {err}"}
    cmd = [str(python), str(POMDP_PY_SCRIPT), "--episodes", str(episodes), "--num-sims", str(num_sims),
           "--ucb-c", str(ucb_c), "--max-depth", str(max_depth), "--particles", str(n_particles), "--seed", str(seed)]
    return run_json_subprocess(cmd)


def run_json_subprocess(cmd: list[str]) -> dict:
    """Run a peer's benchmark script; its last stdout line as JSON plus ``wall_seconds``, or an ``error``."""
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        return {"error": f"{Path(cmd[1]).name} exited {proc.returncode}: {proc.stderr.strip()[-2000:]}"}
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    result["wall_seconds"] = time.perf_counter() - t0
    return result


def run_pomdpplanners(episodes: int, num_sims: int, n_particles: int, seed: int, unfixed: bool = False) -> dict:
    """pomdpplanners' POMCPOW on LightDark1D (``LIGHTDARK_POMCPOW``'s c, k_obs, alpha_obs, depth 50), in its own
    venv; its JSON line, or an ``error``. ``unfixed``: its observation weighting as shipped."""
    try:
        python = setup_pomdpplanners_venv()
    except (subprocess.CalledProcessError, OSError) as err:
        return {"error": f"could not set up {POMDPPLANNERS_VENV}: {err}"}
    p = LIGHTDARK_POMCPOW
    cmd = [str(python), str(POMDPPLANNERS_SCRIPT), "--episodes", str(episodes), "--num-sims", str(num_sims),
           "--ucb-c", str(p["ucb_c"]), "--k-obs", str(p["k_obs"]), "--alpha-obs", str(p["alpha_obs"]),
           "--max-depth", "50", "--particles", str(n_particles), "--seed", str(seed), "--rollout", p["rollout"],
           *(["--unfixed"] if unfixed else [])]
    return run_json_subprocess(cmd)


def lightdark_section(ours: dict, theirs: dict, theirs_unfixed: dict | None = None) -> dict:
    """The JSON's lightdark1d part: both planners measured in this run, ``ratio`` = ours / theirs sims/s."""
    rate = theirs.get("sims_per_second")
    section = {
        "ours_pomcpow": ours,
        "pomdpplanners_pomcpow": theirs,
        "ratio": ours["sims_per_second"] / rate if rate else None,
        "means": {"ours": [ours["mean"], ours["stderr"]],
                  "pomdpplanners": [theirs["mean"], theirs["stderr"]] if "mean" in theirs else None},
    }
    if theirs_unfixed is not None:
        section["pomdpplanners_pomcpow_unfixed"] = theirs_unfixed
    return section


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="POMCP / POMCPOW simulations per second; prints one JSON line")
    parser.add_argument("--episodes", type=int, default=None, help="tiger episodes (default 100; --quick 20)")
    parser.add_argument("--lightdark-episodes", type=int, default=None, help="default 100; --quick 10")
    parser.add_argument("--num-sims", type=int, default=1000)
    parser.add_argument("--particles", type=int, default=1000, help="belief particles (both planners)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="few episodes: a smoke check, not a measurement")
    parser.add_argument("--skip-pomdp-py", action="store_true")
    parser.add_argument("--skip-pomdpplanners", action="store_true")
    parser.add_argument("--unfixed-too", action="store_true",
                        help="also run pomdpplanners with its observation weighting as shipped (the bug)")
    parser.add_argument("--setup", action="store_true", help="only create the two reference venvs, then exit")
    args = parser.parse_args(argv)
    if args.setup:
        print(setup_pomdp_py_venv(quiet=False))
        print(setup_pomdpplanners_venv(quiet=False))
        return
    tiger_episodes = args.episodes or (20 if args.quick else 100)
    ld_episodes = args.lightdark_episodes or (10 if args.quick else 100)

    ours_tiger = run_ours("tiger", "pomcp", tiger_episodes, args.num_sims, args.particles, args.seed)
    tiger_cfg = ours_tiger["config"]
    theirs = ({"skipped": True} if args.skip_pomdp_py else
              run_pomdp_py(tiger_episodes, args.num_sims, tiger_cfg["ucb_c"], tiger_cfg["max_depth"],
                           args.particles, args.seed))
    ours_ld = run_ours("lightdark1d", "pomcpow", ld_episodes, args.num_sims, args.particles, args.seed,
                       **LIGHTDARK_POMCPOW)
    skip = {"skipped": True}
    theirs_ld = skip if args.skip_pomdpplanners else run_pomdpplanners(
        ld_episodes, args.num_sims, args.particles, args.seed)
    theirs_ld_unfixed = None if args.skip_pomdpplanners or not args.unfixed_too else run_pomdpplanners(
        ld_episodes, args.num_sims, args.particles, args.seed, unfixed=True)

    ratio = ours_tiger["sims_per_second"] / theirs["sims_per_second"] if theirs.get("sims_per_second") else None
    print(json.dumps({
        "benchmark": "planner_speed",
        "quick": args.quick,
        "host": {"python": platform.python_version(), "machine": platform.machine(), "cpus": os.cpu_count()},
        "tiger": {
            "ours_pomcp": ours_tiger,
            "pomdp_py_pomcp": theirs,
            "ratio_sims_per_second_ours_over_pomdp_py": ratio,
            # Both means are noisy (SE ~0.7 at 100 episodes); these say what a perfect planner would score.
            "exact_optimal_value": exact_value("tiger"),
            "listen_once_then_open_value": threshold_policy_value(make_domain("tiger"), 1),
        },
        "lightdark1d": lightdark_section(ours_ld, theirs_ld, theirs_ld_unfixed),
        "targets": TARGETS,
    }))


if __name__ == "__main__":
    main()
