"""A near-optimal reference value for LightDark1D: what a policy that plans in belief space achieves.

Table I's LightDark1D cell has no exact optimum (continuous state and readings), so this study computes a
reference: value iteration over Gaussian beliefs (mean m and standard deviation s of the agent's position)
with the domain's own model -- a move shifts m by +-1, then one reading at the new position updates (m, s)
as a Kalman step whose noise is the rms of s(y) over y ~ N(m, s^2); stop earns +10 / -10 by P(|y| < 1).
The resulting policy then acts on the project's own 1000-particle filter in the same episodes
``pipeline.evaluate`` runs (episode i of seed s from ``SeedSequence([s, i])``), reading m, s and P(|y| < 1)
off the particles. No knob is fitted to any seed: the grids are fixed below and only set the DP's accuracy.

The value it scores is a lower bound on the optimum (it is one policy); the known-state value (7.55) is an
upper bound. Prints one JSON line.

    python benchmarks/studies/lightdark1d_reference.py --seed 0 --episodes 100
"""
from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np
from scipy.special import ndtr

from planning.core.belief import ParticleBelief
from planning.core.simulate import episode_streams, run_episode
from planning.core.updater import ParticleFilter, ParticleFilterConfig
from planning.domains.lightdark1d import (CORRECT_REWARD, GOAL_RADIUS, INCORRECT_REWARD, LightDark1D,
                                         observation_std)

MEANS = np.arange(-16.0, 21.0 + 1e-9, 0.05)
"""Grid of belief means (position units); wide enough that no episode leaves it."""
LOG_STDS = np.linspace(math.log(0.003), math.log(5.0), 80)
"""Grid of log belief standard deviations: 3 mm (at the light) to 5 (wider than b0's 3)."""
QUADRATURE = 24
"""Gauss-Hermite nodes for the expectations over y and over the reading."""


def interp(tables: dict, name: str, m, log_s) -> np.ndarray:
    """Bilinear interpolation of ``tables[name]`` (means x log_stds) at (m, log_s), clamped to the grid."""
    table, means, log_stds = tables[name], tables["means"], tables["log_stds"]
    m, log_s = np.asarray(m, dtype=float), np.asarray(log_s, dtype=float)
    fm = (np.clip(m, means[0], means[-1]) - means[0]) / (means[1] - means[0])
    fs = (np.clip(log_s, log_stds[0], log_stds[-1]) - log_stds[0]) / (log_stds[1] - log_stds[0])
    i = np.minimum(fm.astype(int), len(means) - 2)
    j = np.minimum(fs.astype(int), len(log_stds) - 2)
    a, b = fm - i, fs - j
    return ((1 - a) * (1 - b) * table[i, j] + a * (1 - b) * table[i + 1, j]
            + (1 - a) * b * table[i, j + 1] + a * b * table[i + 1, j + 1])


def stop_reward(inside):
    """Expected reward of stopping when the position is inside the goal with probability ``inside``."""
    return CORRECT_REWARD * inside + INCORRECT_REWARD * (1.0 - inside)


def stop_value(m, s):
    """Expected reward of stopping with the position ~ N(m, s^2)."""
    return stop_reward(ndtr((GOAL_RADIUS - m) / s) - ndtr((-GOAL_RADIUS - m) / s))


def solve(discount: float = 0.9, means: np.ndarray = MEANS, log_stds: np.ndarray = LOG_STDS,
          tol: float = 1e-6, max_iters: int = 500) -> dict[str, np.ndarray]:
    """Value iteration on the Gaussian-belief grid (evenly spaced ``means`` and ``log_stds``); returns the
    grids, the stop value, Q of moves -1 and +1 and the value."""
    m, log_s = np.meshgrid(means, log_stds, indexing="ij")
    s = np.exp(log_s)
    nodes, weights = np.polynomial.hermite_e.hermegauss(QUADRATURE)
    weights = weights / weights.sum()
    stop = stop_value(m, s)
    moves = {}
    for move in (-1, 1):
        m1 = m + move
        ys = m1[..., None] + s[..., None] * nodes
        noise = np.sqrt((observation_std(ys) ** 2 * weights).sum(-1))
        s_post = 1.0 / np.sqrt(1.0 / s**2 + 1.0 / noise**2)
        spread = np.sqrt(np.maximum(s**2 - s_post**2, 0.0))  # std of the posterior mean over readings
        moves[move] = (m1[..., None] + spread[..., None] * nodes, np.log(s_post)[..., None])
    tables = {"means": means, "log_stds": log_stds, "stop": stop, "value": stop.copy()}
    for _ in range(max_iters):
        q = {move: discount * (interp(tables, "value", pm, np.broadcast_to(ps, pm.shape)) * weights).sum(-1)
             for move, (pm, ps) in moves.items()}
        new = np.maximum(stop, np.maximum(q[-1], q[1]))
        delta = float(np.abs(new - tables["value"]).max())
        tables["value"] = new
        if delta < tol:
            break
    return tables | {"q_minus": q[-1], "q_plus": q[1]}


class ReferencePolicy:
    """Acts on a particle belief by the DP's tables: stop where P(|y| < 1) (from the particles) is worth
    at least the better move's Q at the belief's (mean, std)."""

    def __init__(self, tables: dict[str, np.ndarray]) -> None:
        self.tables = tables

    def plan(self, belief: ParticleBelief, rng) -> tuple[tuple, dict]:
        y = np.array([p[0] for p in belief.particles])
        w = belief.probabilities
        mean = float(w @ y)
        std = max(math.sqrt(float(w @ (y - mean) ** 2)), 1e-6)
        stop = stop_reward(float(w[np.abs(y) < GOAL_RADIUS].sum()))
        q_minus = float(interp(self.tables, "q_minus", mean, math.log(std)))
        q_plus = float(interp(self.tables, "q_plus", mean, math.log(std)))
        if stop >= max(q_minus, q_plus):
            return (0,), {}
        return ((-1,) if q_minus > q_plus else (1,)), {}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--particles", type=int, default=1000, help="the updater's particles (Table I: 1000)")
    args = parser.parse_args()
    if args.episodes < 1 or args.particles < 1:
        parser.error("--episodes and --particles must be >= 1")
    domain = LightDark1D()
    t0 = time.perf_counter()
    tables = solve(domain.info.discount)
    solve_seconds = time.perf_counter() - t0
    policy = ReferencePolicy(tables)
    config = ParticleFilterConfig(n_particles=args.particles)
    returns, steps, successes = [], [], 0
    for i in range(args.episodes):
        rngs = episode_streams(args.seed, i)
        belief = ParticleBelief.from_sampler(domain.sample_initial_state, args.particles, rngs["initial_belief"])
        result = run_episode(domain, policy, ParticleFilter(domain, config), belief,
                             world_rng=rngs["world"], agent_rng=rngs["agent"])
        returns.append(result.discounted_return)
        steps.append(result.steps)
        successes += int(result.rewards[-1] > 0)
    r = np.array(returns)
    print(json.dumps({
        "study": "lightdark1d_reference",
        "seed": args.seed,
        "episodes": args.episodes,
        "particles": args.particles,
        "dp_value_at_b0": float(interp(tables, "value", domain.initial_mean, math.log(domain.initial_std))),
        "mean_return": float(r.mean()),
        "stderr": float(r.std(ddof=1) / math.sqrt(len(r))) if len(r) > 1 else 0.0,
        "successes": successes,
        "mean_steps": float(np.mean(steps)),
        "solve_seconds": round(solve_seconds, 2),
    }))


if __name__ == "__main__":
    main()
