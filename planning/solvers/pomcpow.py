"""POMCPOW (Sunberg & Kochenderfer 2018): action and observation progressive widening with weighted
particle beliefs at observation nodes. With ``hpw=True`` actions are chosen by Hierarchical Progressive
Widening (Algorithm 3 of the STRUG paper). An optional belief-dependent reward (``planning.core.belief_reward``)
is added to the domain reward at every observation node: the STRUG and entropy-regularized solvers are
this search with such a reward.

Correctness note pinned by a test: a particle appended to an existing observation node is weighted by
Z(o_node | s, a, s'), the likelihood of *that node's own* observation, not of the observation the
simulation happened to generate. One deviation from the paper, also pinned by a test: where the generated
observation matches the child exactly, or the step ends the episode, the simulation continues with its own
(s', r), not a resample of B(hao); only a non-terminal pick from a saturated C(ha) resamples.
"""
from __future__ import annotations

import bisect
import math
import time
from dataclasses import dataclass
from typing import Any, ClassVar

from planning.core.belief import ParticleBelief, cumulative_weights
from planning.core.belief_reward import BeliefDependentReward
from planning.core.pomdp import POMDP
from planning.core.random_source import FastRandom
from planning.solvers.common import (
    SearchBudget,
    check_rollout,
    default_ucb_c,
    heuristic_rollout,
    random_rollout,
    require_heuristic,
    validate_common,
)
from planning.solvers.leaf_belief import belief_heuristic_rollout, next_leaf_belief, root_leaf_belief
from planning.solvers.macro import macro_model, primitive_of, repeat_ladder
from planning.solvers.tree import (
    ActionNode,
    BeliefNode,
    lower_confidence_best,
    most_visited,
    select_action,
    tree_stats,
)


FINAL_ACTIONS = ("q", "visits", "lcb")


@dataclass(frozen=True)
class POMCPOWConfig:
    """POMCPOW hyperparameters (also the Hydra schema of ``solver=pomcpow``)."""

    solver_name: ClassVar[str] = "pomcpow"

    num_sims: int | None = 1000
    """Simulations per decision (None: only max_seconds limits)."""
    max_seconds: float | None = None
    """Wall-clock seconds per decision (None: only num_sims limits)."""
    ucb_c: float | None = None
    """UCB exploration constant; None uses the domain's maximum one-step reward (the STRUG paper's c)."""
    max_depth: int = 50
    """Deepest tree-plus-rollout depth of a simulation (capped by the belief's ``steps_left``)."""
    rollout: str = "random"
    """'random' (uniform schema actions); 'heuristic' (the domain's heuristic_plan for the rollout state,
    i.e. as if the state were known); 'belief_heuristic' (the heuristic_plan of a state drawn from the
    leaf's belief, executed from the rollout state: see planning.solvers.leaf_belief)."""
    leaf_particles: int = 20
    """Particles per node's leaf belief (``rollout='belief_heuristic'`` only)."""
    k_action: float = 4.0
    """Action widening: a node holds at most k_action * N^alpha_action actions."""
    alpha_action: float = 0.25
    """Action widening exponent."""
    k_obs: float = 4.0
    """Observation widening: an action node holds at most k_obs * N^alpha_obs observations."""
    alpha_obs: float = 0.1
    """Observation widening exponent."""
    action_widening: bool | None = None
    """Widen actions; None: only when the schema has continuous parameters (else all actions are tried)."""
    hpw: bool = False
    """Hierarchical Progressive Widening: discrete choices by UCB, then widening of continuous parameters."""
    observation_samples: int = 8
    """Observations drawn to estimate a belief-dependent reward's expectation E_o[.] (when one is used)."""
    backup: str = "mean"
    """Value a belief node passes up: ``mean`` the simulation's return (POMCP); ``max`` its best action's
    value (max at decisions, mean over observations), which keeps deep exploration of a good branch from
    diluting it below fresh, optimistically rolled-out siblings; ``robust`` the value of its most visited
    action (ties by value), which exploration does not dilute either and one lucky few-visit child cannot
    inflate."""
    bonus_realized: bool = False
    """Add, per simulation, the belief-dependent reward of the observation child it reached, R(b, b_child)
    from the two nodes' cached summaries, instead of the action's frozen E_o estimate: along a path the
    TRU-style bonuses then telescope (U(b_root) - U(b_leaf)), so independently noisy estimates at many
    children cannot be farmed by a max over them. The action's ``bonus`` is their running mean."""
    bonus_refresh: bool = False
    """Re-estimate an action's belief-dependent bonus as it is revisited (at visits 1, 2, 4, ...), averaging
    the draws, instead of freezing the first ``observation_samples``-draw estimate. False: estimated once."""
    max_repeat: int = 1
    """Temporal abstraction: a new tree action also draws a repeat count k in 1, 2, 4, ... max_repeat (the
    primitive run k times, discounted rewards summed, last observation kept; planning.solvers.macro), which
    HPW / action widening widen like a continuous parameter. The episode still executes one primitive per
    decision. 1: off (every tree action is one primitive step)."""
    repeat_actions: str = "continuous"
    """Which actions take a repeat count when ``max_repeat`` > 1: ``continuous`` those with continuous
    parameters (k is widened with them); ``all`` every action, parameterless ones too -- on a finite schema
    that multiplies the branching UCB must try in full, and a repeated reading keeps only its last one."""
    final_action: str = "q"
    """How the root action is chosen: ``q`` the highest value estimate; ``visits`` the most simulated (robust
    under widening, where a fresh child seen once by a rollout can carry an optimistic value); ``lcb`` the
    highest lower confidence bound q - c sqrt(log N / n), UCB's mirror with the same c (an action whose
    value rests on a few lucky rollouts, e.g. an irreversible one under a rare hypothesis, cannot win)."""

    def __post_init__(self) -> None:
        SearchBudget(self.num_sims, self.max_seconds)
        name = self.solver_name
        validate_common(name, self.max_depth, self.ucb_c)
        if self.observation_samples < 1:
            raise ValueError(f"{name}.observation_samples must be >= 1, got {self.observation_samples}")
        check_rollout(name, self.rollout, ("random", "heuristic", "belief_heuristic"))
        if self.leaf_particles < 1:
            raise ValueError(f"{name}.leaf_particles must be >= 1, got {self.leaf_particles}")
        if self.backup not in ("mean", "max", "robust"):
            raise ValueError(f"{name}.backup={self.backup!r}, expected mean, max or robust")
        if self.max_repeat < 1:
            raise ValueError(f"{name}.max_repeat must be >= 1, got {self.max_repeat}")
        if self.repeat_actions not in ("continuous", "all"):
            raise ValueError(f"{name}.repeat_actions={self.repeat_actions!r}, expected continuous or all")
        if self.final_action not in FINAL_ACTIONS:
            raise ValueError(f"{name}.final_action={self.final_action!r}, expected one of {FINAL_ACTIONS}")
        for field in ("k_action", "k_obs"):
            if not getattr(self, field) > 0:
                raise ValueError(f"{name}.{field} must be > 0, got {getattr(self, field)}")
        for field in ("alpha_action", "alpha_obs"):
            if not 0 <= getattr(self, field) <= 1:
                raise ValueError(f"{name}.{field} must be in [0, 1], got {getattr(self, field)}")


def _visits_then_value(a: ActionNode) -> tuple[int, float]:
    return a.n, a.q


class POMCPOW:
    """``plan(belief, rng) -> (action, info)``; ``belief_reward`` adds R(s, a, b, b') to the domain reward."""

    def __init__(
        self,
        domain: POMDP,
        config: POMCPOWConfig = POMCPOWConfig(),
        belief_reward: BeliefDependentReward | None = None,
    ) -> None:
        self.domain = domain
        self.config = config
        self.model = macro_model(domain, config.max_repeat)  # steps Macro actions too when macros are on
        self.repeats = repeat_ladder(config.max_repeat)
        self.repeat_all = config.repeat_actions == "all"
        self.c = default_ucb_c(domain, config.ucb_c)
        require_heuristic(domain, config.rollout)
        self.belief_reward = belief_reward
        self._belief_reward = belief_reward
        self.schema = domain.action_schema
        widen = config.action_widening
        self.action_widening = (not self.schema.is_discrete) if widen is None else widen
        self.all_actions = self.schema.prefixes() if self.schema.is_discrete else None
        self.continuous_obs = domain.info.continuous_observations
        self._depth = config.max_depth
        self.belief_leaves = config.rollout == "belief_heuristic"
        self.loglik = getattr(self.model, "obs_log_likelihood", None)
        if self.continuous_obs and self.loglik is None:
            raise ValueError(f"pomcpow needs obs_log_likelihood for continuous observations ({domain.info.name})")
        # The plain search (every action tried, no macros, mean backup, no leaf beliefs) has an inlined loop.
        self.plain = (not config.hpw and not self.action_widening and len(self.repeats) == 1
                      and config.backup == "mean" and not self.belief_leaves)

    def plan(self, belief: ParticleBelief, rng) -> tuple[tuple, dict[str, Any]]:
        """Search from ``belief``; return the action with the highest value estimate and search counts."""
        return self.search(belief, rng, self.belief_reward)

    def search(self, belief: ParticleBelief, rng, belief_reward: BeliefDependentReward | None):
        """``plan`` with an explicit belief-dependent reward (STRUG builds a new one per decision)."""
        self._belief_reward = belief_reward
        frng = FastRandom.wrap(rng)
        t0 = time.perf_counter()
        root = BeliefNode()
        self._depth = belief.planning_horizon(self.config.max_depth)  # never plan past the episode's end
        if belief_reward is not None:
            root.summary = belief_reward.root_belief(belief, frng)
        if self.belief_leaves:
            root.leaf_belief = root_leaf_belief(belief, self.config.leaf_particles, frng)
        cumulative = cumulative_weights(belief.probabilities)
        sims, deepest = 0, 0
        simulate = self._simulate_plain if self.plain and belief_reward is None else self._simulate
        particles, choice_index = belief.particles, frng.choice_index
        for _ in SearchBudget(self.config.num_sims, self.config.max_seconds).iterations():
            depth = simulate(particles[choice_index(cumulative)], root, frng)
            if depth > deepest:
                deepest = depth
            sims += 1
        if self.config.final_action == "visits":
            best = most_visited(root, len(self.schema.discrete))
        elif self.config.final_action == "lcb":
            best = lower_confidence_best(root, self.c)
        else:
            best = max((a for a in root.actions if a.n > 0), key=lambda a: a.q)
        info = {"simulations": sims, "seconds": time.perf_counter() - t0, "depth_reached": deepest}
        info.update(tree_stats(root))
        info["chosen_bonus"] = best.bonus or 0.0
        info["chosen_repeat"] = best.repeat
        return primitive_of(best.action), info  # receding horizon: the first step of the best macro

    def _simulate(self, state, node: BeliefNode, rng: FastRandom) -> int:
        """One simulation from ``node`` (iterative: a path of (belief node, action node, reward plus bonus) is
        backed up)."""
        domain, cfg = self.domain, self.config
        gamma = domain.info.discount
        path: list[tuple[BeliefNode, ActionNode, float]] = []
        depth, value = 0, 0.0
        reward_fn = self._belief_reward
        max_depth = self._depth
        refresh = cfg.bonus_refresh and reward_fn is not None
        realized = cfg.bonus_realized and reward_fn is not None
        while depth < max_depth:
            anode = select_action(self, node, rng, max_depth - depth)
            if realized:
                if anode.bonus is None:
                    anode.bonus = 0.0
            elif anode.bonus is None or (refresh and anode.n == anode.bonus_next):
                self._estimate_bonus(node, anode, rng)
            onode, state, reward, done, new = self._transition(node, anode, state, rng)
            if not realized:
                bonus = anode.bonus
            elif done or node.summary is None or onode.summary is None:
                bonus = 0.0  # no bonus on terminal steps, as in _estimate_bonus
            else:
                bonus = reward_fn(state, anode.action, node.summary, onode.summary)
                anode.bonus += (bonus - anode.bonus) / (anode.n + 1)
            path.append((node, anode, reward + bonus))  # domain reward plus the belief-dependent reward
            depth += anode.repeat  # model steps, so the horizon counts a macro's k steps
            if done:
                break
            if new:
                value = self._rollout(state, max_depth - depth, rng, onode)
                break
            node = onode
        max_backup, robust_backup = cfg.backup == "max", cfg.backup == "robust"
        for bnode, anode, reward in reversed(path):
            discount = gamma if anode.repeat == 1 else gamma ** anode.repeat  # what follows a macro: g^k
            value = reward + discount * value
            bnode.n += 1
            anode.n += 1
            anode.q += (value - anode.q) / anode.n
            if anode.prefix_stats is not None:
                for stat in anode.prefix_stats:
                    stat[0] += 1
                    stat[1] += (value - stat[1]) / stat[0]
            if max_backup:  # the belief node's value is its best action's, not this simulation's return
                value = max(a.q for a in bnode.actions if a.n > 0)
            elif robust_backup:  # ... or its most visited action's
                value = max(bnode.actions, key=_visits_then_value).q
        return depth

    def _simulate_plain(self, state, node: BeliefNode, rng: FastRandom) -> int:
        """``_simulate`` for the plain search with no belief-dependent reward, inlined: the same draws in the
        same order and the same arithmetic (``_transition``, ``select_action`` and the backup, one step per
        action, bonus 0), without their calls. Returns the depth reached."""
        gamma, c = self.domain.info.discount, self.c
        step, loglik, continuous = self.model.step, self.loglik, self.continuous_obs
        k_obs, alpha_obs = self.config.k_obs, self.config.alpha_obs
        all_actions, max_depth = self.all_actions, self._depth
        rand, log, sqrt, exp, inf = rng.random, math.log, math.sqrt, math.exp, math.inf
        bisect_right = bisect.bisect_right
        path: list[tuple[BeliefNode, ActionNode, float]] = []
        depth, value = 0, 0.0
        while depth < max_depth:
            actions = node.actions
            if not actions:
                actions = node.actions = [ActionNode(a) for a in all_actions]
            parent_n = node.n  # tree._ucb_action: an untried child first, else the highest UCB
            log_n = log(parent_n) if parent_n > 0 else 0.0
            anode, best = None, -inf
            for child in actions:
                n = child.n
                if n == 0:
                    anode = child
                    break
                score = child.q + c * sqrt(log_n / n)
                if score > best:
                    anode, best = child, score
            if anode.bonus is None:
                anode.bonus, anode.bonus_next = 0.0, 1
            action = anode.action
            sp, obs, reward, done = step(state, action, rng)
            obs_list = anode.obs_list
            if continuous and len(obs_list) > k_obs * anode.n ** alpha_obs:
                x = rand() * anode.m_total  # ActionNode.pick_observation
                onode = obs_list[-1]
                for o in obs_list:
                    x -= o.m
                    if x < 0:
                        onode = o
                        break
                weight = exp(loglik(onode.obs, sp, action))  # the node's own observation
                new, picked = False, True
            else:
                picked = False
                onode = anode.obs_children.get(obs)
                new = onode is None
                if new:
                    onode = anode.add_observation(obs)
                onode.m += 1
                anode.m_total += 1
                weight = exp(loglik(obs, sp, action)) if continuous else 1.0
            states, cum_w = onode.states, onode.cum_w  # ObsNode.push
            states.append(sp)
            onode.rewards.append(reward)
            onode.dones.append(done)
            cum_w.append((cum_w[-1] if cum_w else 0.0) + weight)
            if picked and not done:  # ObsNode.sample_particle
                total = cum_w[-1]
                if total > 0.0:
                    i = min(bisect_right(cum_w, rand() * total), len(states) - 1)
                else:
                    i = min(int(rand() * len(states)), len(states) - 1)
                sp, reward, done = states[i], onode.rewards[i], onode.dones[i]
            path.append((node, anode, reward))
            depth += 1
            if done:
                break
            if new:
                value = self._rollout(sp, max_depth - depth, rng, onode)
                break
            node, state = onode, sp
        for bnode, anode, reward in reversed(path):
            value = reward + anode.bonus + gamma * value
            bnode.n += 1
            n = anode.n = anode.n + 1
            anode.q += (value - anode.q) / n
        return depth

    def _estimate_bonus(self, node: BeliefNode, anode: ActionNode, rng) -> None:
        """Set, or with ``bonus_refresh`` average in one more draw of, E_o[belief-dependent reward] of ``anode``.

        Refreshes fall at visits 1, 2, 4, 8, ... (``bonus_next`` is the next visit count to refresh
        at), so a node visited n times holds about log2(n) + 1 estimates at that many times the first cost.
        """
        reward_fn = self._belief_reward
        has_summary = reward_fn is not None and node.summary is not None
        estimate = reward_fn.expected(node.summary, anode.action, rng) if has_summary else 0.0
        if anode.bonus is None:
            anode.bonus, anode.bonus_next = estimate, 1
            return
        draws = anode.bonus_next.bit_length()  # estimates so far, at visits 0 (first), 1, 2, 4, ...
        anode.bonus += (estimate - anode.bonus) / (draws + 1)
        anode.bonus_next *= 2

    def _transition(self, node: BeliefNode, anode: ActionNode, state, rng: FastRandom):
        """Step the model and place the result under an observation child of ``anode``.

        Returns (obs node, next state, reward, done, whether the obs node is new).
        """
        cfg = self.config
        sp, obs, reward, done = self.model.step(state, anode.action, rng)
        if self.continuous_obs and len(anode.obs_list) > cfg.k_obs * anode.n ** cfg.alpha_obs:
            onode = anode.pick_observation(rng)
            weight = math.exp(self.loglik(onode.obs, sp, anode.action))  # the node's own observation
            onode.push(sp, reward, done, weight)
            if not done:  # a terminal step has no continuation: its own (s', r) is an exact draw of r
                sp, reward, done = onode.sample_particle(rng)
            # M(hao) counts only generations while widening is open: Sunberg & Kochenderfer (2018), the
            # POMCPOW algorithm increments M(hao) inside the |C(ha)| <= k_o N(ha)^alpha_o branch and
            # only samples o by M in the else branch (POMCPOW.jl likewise pushes to ``generated`` only
            # there). Counting the picks too makes the pick distribution rich-get-richer instead of the
            # frequency with which G produced each observation.
            return onode, sp, reward, done, False
        onode = anode.obs_children.get(obs)
        new = onode is None
        if new:
            onode = anode.add_observation(obs)
            reward_fn = self._belief_reward
            # Information that arrives with the episode's end is worth nothing: no bonus on terminal steps.
            if reward_fn is not None and node.summary is not None and not done:
                onode.summary = reward_fn.next_belief(node.summary, anode.action, obs, rng)
            if self.belief_leaves and not done:
                onode.leaf_belief = next_leaf_belief(
                    self.model, node.leaf_belief, anode.action, obs, sp, cfg.leaf_particles, rng,
                    self.loglik if self.continuous_obs else None)
        onode.m += 1
        anode.m_total += 1
        weight = math.exp(self.loglik(obs, sp, anode.action)) if self.continuous_obs else 1.0
        onode.push(sp, reward, done, weight)
        # G produced this very observation, so (s', r) is itself an exact draw given (h, a, o): continuing
        # with it keeps Q an average of independent draws; a resample of B(hao) would repeat early particles.
        return onode, sp, reward, done, new

    def _rollout(self, state, depth: int, rng, leaf: BeliefNode) -> float:
        if depth <= 0:
            return 0.0
        if self.belief_leaves:
            return belief_heuristic_rollout(self.domain, state, leaf.leaf_belief, depth, rng)
        if self.config.rollout == "heuristic":
            return heuristic_rollout(self.domain, state, depth, rng)
        return random_rollout(self.domain, state, depth, rng, self.schema.sample)
