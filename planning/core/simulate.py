"""Episode simulation: the true state evolves by the domain; the agent sees only observations."""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from planning.core.belief import ParticleBelief
from planning.core.pomdp import POMDP
from planning.core.spaces import Action


class Planner(Protocol):
    """``plan(belief, rng) -> (action, info)``; a planner keeps no agent state between calls."""

    def plan(self, belief: ParticleBelief, rng: np.random.Generator) -> tuple[Action, dict[str, Any]]: ...


class Updater(Protocol):
    def update(self, belief: ParticleBelief, action: Action, obs, rng) -> tuple[ParticleBelief, Any]: ...


@dataclass
class EpisodeResult:
    """One episode's outcome. ``discounted_return`` = sum_t gamma^t r_t."""

    discounted_return: float
    undiscounted_return: float
    steps: int
    actions: list = field(default_factory=list)
    observations: list = field(default_factory=list)
    rewards: list = field(default_factory=list)
    states: list = field(default_factory=list)
    plan_infos: list = field(default_factory=list)
    depletions: int = 0
    planning_seconds: float = 0.0
    simulations: int = 0
    beliefs: list = field(default_factory=list)


STREAMS = ("world", "agent", "initial_belief")
"""The independent random streams of one episode: the world's, the agent's, the initial belief's."""


def episode_streams(seed: int, episode: int) -> dict[str, np.random.Generator]:
    """Independent generators for episode ``episode`` of a run seeded ``seed`` (``STREAMS``): episode i
    depends only on (seed, i), so runs and their resumes repeat it exactly."""
    children = np.random.SeedSequence([seed, episode]).spawn(len(STREAMS))
    return {name: np.random.default_rng(child) for name, child in zip(STREAMS, children)}


def run_episode(
    domain: POMDP,
    planner: Planner,
    updater: Updater,
    initial_belief: ParticleBelief,
    world_rng: np.random.Generator,
    agent_rng: np.random.Generator,
    max_steps: int | None = None,
    keep_beliefs: bool = False,
) -> EpisodeResult:
    """Run one episode. The world draws only from ``world_rng``, the agent only from ``agent_rng``.

    The true initial state is drawn from the domain's b0 (the agent's ``initial_belief`` is a particle
    approximation of the same b0). The episode ends on ``done`` or after ``max_steps`` (default the domain's).
    An ``initial_belief`` without ``steps_left`` gets the horizon, so planners see the time to go.
    """
    horizon = domain.info.max_steps if max_steps is None else max_steps
    if horizon < 1:
        raise ValueError(f"max_steps must be >= 1, got {horizon}")
    gamma = domain.info.discount
    state = domain.sample_initial_state(world_rng)
    belief = initial_belief if initial_belief.steps_left is not None else replace(initial_belief, steps_left=horizon)
    result = EpisodeResult(0.0, 0.0, 0, states=[state])
    if keep_beliefs:
        result.beliefs.append(belief)
    discount = 1.0
    reset = getattr(planner, "reset", None)
    if reset is not None:  # a planner with per-episode phases (active learning) starts afresh
        reset()
    for _ in range(horizon):
        t0 = time.perf_counter()
        action, info = planner.plan(belief, agent_rng)
        result.planning_seconds += time.perf_counter() - t0
        result.simulations += int(info.get("simulations", 0))
        state, obs, reward, done = domain.step(state, action, world_rng)
        result.discounted_return += discount * reward
        result.undiscounted_return += reward
        discount *= gamma
        result.steps += 1
        result.actions.append(action)
        result.observations.append(obs)
        result.rewards.append(reward)
        result.states.append(state)
        result.plan_infos.append(info)
        if done:
            break
        notify = getattr(planner, "notify", None)
        if notify is not None:  # a tree-reusing planner keeps the subtree under (action, obs)
            notify(action, obs)
        belief, update_info = updater.update(belief, action, obs, agent_rng)
        result.depletions += int(getattr(update_info, "depleted", False))
        if keep_beliefs:
            result.beliefs.append(belief)
    return result
