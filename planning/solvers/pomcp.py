"""POMCP (Silver & Veness 2010): UCT over action-observation histories, particles sampled from the root.

On domains with continuous actions or observations it runs on a discretization, as in the POMCPOW paper
(Sunberg & Kochenderfer 2018): each continuous action parameter on ``action_values`` grid values and
continuous observations binned to multiples of ``obs_bin``.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

from planning.core.belief import ParticleBelief, cumulative_weights
from planning.core.observations import discretize_observation
from planning.core.pomdp import POMDP
from planning.core.random_source import FastRandom
from planning.core.spaces import finite_actions
from planning.solvers.macro import Macro, macro_model, primitive_of, repeat_ladder
from planning.solvers.common import (
    SearchBudget,
    check_rollout,
    default_ucb_c,
    heuristic_rollout,
    random_rollout,
    require_heuristic,
    validate_common,
)


@dataclass(frozen=True)
class POMCPConfig:
    """POMCP hyperparameters (also the Hydra schema of ``solver=pomcp``)."""

    num_sims: int | None = 1000
    """Simulations per decision (None: only max_seconds limits)."""
    max_seconds: float | None = None
    """Wall-clock seconds per decision (None: only num_sims limits)."""
    ucb_c: float | None = None
    """UCB exploration constant; None uses the domain's maximum one-step reward (the STRUG paper's c)."""
    max_depth: int = 50
    """Deepest tree-plus-rollout depth of a simulation (capped by the belief's ``steps_left``)."""
    rollout: str = "random"
    """'random' (uniform actions) or 'heuristic' (the domain's heuristic_plan from the rollout state)."""
    reuse_tree: bool = False
    """Keep the subtree under the executed action and received observation for the next decision."""
    action_values: int = 5
    """Grid values per continuous action parameter (continuous domains only)."""
    obs_bin: float = 1.0
    """Bin width for continuous observations (continuous domains only)."""
    max_repeat: int = 1
    """Temporal abstraction (as POMCPOW's): every action is also offered repeated k = 2, 4, ... max_repeat
    times (discounted rewards summed, last observation kept; planning.solvers.macro); the episode executes
    the primitive of the best. 1: off."""
    repeat_actions: str = "continuous"
    """Which actions are offered repeated: ``continuous`` those with (gridded) continuous parameters, ``all``
    every action (as POMCPOW's field)."""

    def __post_init__(self) -> None:
        SearchBudget(self.num_sims, self.max_seconds)
        validate_common("pomcp", self.max_depth, self.ucb_c)
        check_rollout("pomcp", self.rollout)
        if self.action_values < 1:
            raise ValueError(f"pomcp.action_values must be >= 1, got {self.action_values}")
        if self.max_repeat < 1:
            raise ValueError(f"pomcp.max_repeat must be >= 1, got {self.max_repeat}")
        if self.repeat_actions not in ("continuous", "all"):
            raise ValueError(f"pomcp.repeat_actions={self.repeat_actions!r}, expected continuous or all")
        if not self.obs_bin > 0:
            raise ValueError(f"pomcp.obs_bin must be > 0, got {self.obs_bin}")


class _VNode:
    __slots__ = ("n", "children")

    def __init__(self) -> None:
        self.n = 0
        self.children: list[_QNode] | None = None


class _QNode:
    __slots__ = ("action", "n", "q", "children", "repeat")

    def __init__(self, action) -> None:
        self.action = action
        self.repeat = action.repeat if type(action) is Macro else 1
        self.n = 0
        self.q = 0.0
        self.children: dict = {}


class POMCP:
    """``plan(belief, rng) -> (action, info)``."""

    def __init__(self, domain: POMDP, config: POMCPConfig = POMCPConfig()) -> None:
        self.domain = domain
        self.config = config
        self.actions = list(finite_actions(domain.action_schema, config.action_values))
        self.primitives = tuple(self.actions)  # what a random rollout draws from (never a macro)
        self.model = macro_model(domain, config.max_repeat)
        n_choices = len(domain.action_schema.discrete)
        repeatable = [a for a in self.actions if config.repeat_actions == "all" or len(a) > n_choices]
        self.actions += [Macro(a, k) for k in repeat_ladder(config.max_repeat)[1:] for a in repeatable]
        self.c = default_ucb_c(domain, config.ucb_c)
        self.continuous_obs = domain.info.continuous_observations
        require_heuristic(domain, config.rollout)
        self._reused: _VNode | None = None
        self._depth = config.max_depth

    def notify(self, action, obs) -> None:
        """Tell a tree-reusing planner what was executed and observed (no-op without reuse)."""
        root, self._reused = self._reused, None
        if not self.config.reuse_tree or root is None or root.children is None:
            return
        key = discretize_observation(obs, self.config.obs_bin) if self.continuous_obs else obs
        for q in root.children:
            if q.action == action:
                self._reused = q.children.get(key)

    def plan(self, belief: ParticleBelief, rng) -> tuple[tuple, dict]:
        """Search from ``belief`` and return the action with the highest value estimate."""
        frng = FastRandom.wrap(rng)
        root = self._reused if (self.config.reuse_tree and self._reused is not None) else _VNode()
        t0 = time.perf_counter()
        cumulative = cumulative_weights(belief.probabilities)
        particles = belief.particles
        self._depth = belief.planning_horizon(self.config.max_depth)  # never plan past the episode's end
        sims = 0
        depth_reached = 0
        for _ in SearchBudget(self.config.num_sims, self.config.max_seconds).iterations():
            state = particles[frng.choice_index(cumulative)]
            depth_reached = max(depth_reached, self._simulate(state, root, 0, frng))
            sims += 1
        best = max((q for q in root.children or () if q.n > 0), key=lambda q: q.q)
        self._reused = root if self.config.reuse_tree else None
        seconds = time.perf_counter() - t0
        return primitive_of(best.action), {
            "simulations": sims,
            "seconds": seconds,
            "depth_reached": depth_reached,
            "tree_size": _count_nodes(root),
            "q_values": {repr(q.action): q.q for q in root.children or ()},
            "visits": {repr(q.action): q.n for q in root.children or ()},
        }

    def _simulate(self, state, node: _VNode, depth: int, rng: FastRandom) -> int:
        """Run one simulation down the tree from ``node``; returns the deepest tree depth reached."""
        model = self.model
        gamma = model.info.discount
        max_depth = self._depth
        path: list[tuple[_VNode, _QNode, float]] = []
        reached = depth
        value = 0.0
        while True:
            if depth >= max_depth:
                break
            if node.children is None:  # a new leaf: expand it and estimate by rollout
                left = max_depth - depth  # macros longer than the steps left are not offered here
                node.children = [_QNode(a) for a in self.actions if type(a) is not Macro or a.repeat <= left]
                node.n += 1
                value = self._rollout(state, max_depth - depth, rng)
                break
            qnode = self._select(node)
            state, obs, reward, done = model.step(state, qnode.action, rng)
            path.append((node, qnode, reward))
            reached = depth + qnode.repeat
            if done:
                break
            key = discretize_observation(obs, self.config.obs_bin) if self.continuous_obs else obs
            child = qnode.children.get(key)
            if child is None:
                child = qnode.children[key] = _VNode()
            node = child
            depth += qnode.repeat
        for vnode, qnode, reward in reversed(path):
            value = reward + (gamma if qnode.repeat == 1 else gamma**qnode.repeat) * value
            vnode.n += 1
            qnode.n += 1
            qnode.q += (value - qnode.q) / qnode.n
        return reached

    def _select(self, node: _VNode) -> _QNode:
        best, best_score = None, -math.inf
        log_n = math.log(node.n) if node.n > 0 else 0.0
        c = self.c
        for q in node.children:
            if q.n == 0:
                return q
            score = q.q + c * math.sqrt(log_n / q.n)
            if score > best_score:
                best, best_score = q, score
        return best

    def _rollout(self, state, depth: int, rng) -> float:
        if self.config.rollout == "heuristic":
            return heuristic_rollout(self.domain, state, depth, rng)
        actions, n = self.primitives, len(self.primitives)
        return random_rollout(self.domain, state, depth, rng, lambda r: actions[min(int(r.random() * n), n - 1)])


def _count_nodes(root: _VNode) -> int:
    count, stack = 0, [root]
    while stack:
        node = stack.pop()
        count += 1
        for q in node.children or ():
            stack.extend(q.children.values())
    return count
