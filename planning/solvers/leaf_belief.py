"""Leaf beliefs: a few particles per tree node, so a leaf can be valued without knowing the state.

A heuristic rollout from the simulated state s' values a leaf as if s' were known (the plan walks
straight to the goal), so information is worth nothing at the leaves. The ``belief_heuristic`` rollout
instead draws a guess s~ from the leaf's belief, plans for s~ with the domain's ``heuristic_plan``, and
executes that plan from s': the value of committing to a state drawn from what the agent would believe
there (posterior sampling). It is high only where the belief already agrees on a good plan.

Each node keeps ``k`` particles: the parent's, drawn by weight, stepped through the node's action and
weighted by the likelihood of the node's observation (exact matching for discrete observations), plus
the node's own simulated state s' with its likelihood -- s' is one of the node's particles in POMCPOW
too. The root's are ``k`` draws from the belief. Cost: ``k`` model steps per new node.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from planning.core.belief import ParticleBelief
from planning.core.pomdp import POMDP
from planning.core.spaces import Action
from planning.solvers.common import execute_plan


class LeafBelief(NamedTuple):
    """Particles of one tree node's belief with running sums of their weights (for ``choice_index``)."""

    states: tuple
    cumulative: list


def root_leaf_belief(belief: ParticleBelief, k: int, rng) -> LeafBelief:
    """``k`` equally weighted draws from the root belief."""
    drawn = belief.resample(k, rng).particles
    return LeafBelief(tuple(drawn), [float(i + 1) for i in range(k)])


def next_leaf_belief(domain: POMDP, parent: LeafBelief, action: Action, obs, own_state, k: int, rng,
                     loglik=None) -> LeafBelief:
    """The child's leaf belief after (``action``, ``obs``); ``loglik`` is log Z(o | s', a) for continuous
    observations, None for exact matching. ``own_state`` is the s' that generated ``obs``."""
    step = domain.step
    states, logs = [own_state], [loglik(obs, own_state, action) if loglik is not None else 0.0]
    for _ in range(k - 1):
        s = parent.states[rng.choice_index(parent.cumulative)]
        sp, o, _, _ = step(s, action, rng)
        if loglik is not None:
            lw = loglik(obs, sp, action)
        else:
            lw = 0.0 if o == obs else -math.inf
        if lw > -math.inf:
            states.append(sp)
            logs.append(lw)
    top = max(logs)
    if not math.isfinite(top):  # nothing explains obs, not even own_state's own density: keep own_state
        return LeafBelief((own_state,), [1.0])
    cumulative, total = [], 0.0
    for lw in logs:
        total += math.exp(lw - top)
        cumulative.append(total)
    return LeafBelief(tuple(states), cumulative)


def belief_heuristic_rollout(domain: POMDP, state, leaf: LeafBelief, depth: int, rng) -> float:
    """Discounted return, from the simulated ``state``, of the heuristic plan of a guess drawn from ``leaf``."""
    guess = leaf.states[rng.choice_index(leaf.cumulative)]
    return execute_plan(domain, domain.heuristic_plan(guess, depth), state, rng)
