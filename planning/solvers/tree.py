"""Belief-tree nodes and action selection (all actions, action progressive widening, or HPW).

With macros on (``search.repeats`` longer than (1,)), every new action of a controller with continuous
parameters also draws a repeat count k (``planning.solvers.macro``), widened as they are; with
``search.repeat_all`` a controller with none gains children too (its first child is always k = 1).
"""
from __future__ import annotations

import bisect
import math
from typing import Any

from planning.solvers.macro import Macro


class BeliefNode:
    """A history h: visit count, action children, and the belief-dependent reward's summary of b(h)."""

    __slots__ = ("n", "actions", "action_index", "hpw", "summary", "leaf_belief")

    def __init__(self) -> None:
        self.n = 0
        self.actions: list[ActionNode] = []
        self.action_index: dict = {}
        self.hpw: dict | None = None  # partial discrete prefix -> [n, q] and prefix -> continuous children
        self.summary: Any = None
        self.leaf_belief: Any = None  # a few particles of b(h), for belief_heuristic rollouts


class ActionNode:
    """A history-action pair ha: Q estimate, visit count and observation children."""

    __slots__ = ("action", "n", "q", "obs_children", "obs_list", "prefix_stats", "bonus", "m_total", "repeat",
                 "bonus_next")

    def __init__(self, action: tuple, prefix_stats: list | None = None) -> None:
        self.action = action
        self.repeat = action.repeat if type(action) is Macro else 1  # model steps this action spans
        self.bonus_next = 0  # bonus_refresh: the visit count at which ``bonus`` is next re-estimated
        self.n = 0
        self.q = 0.0
        self.obs_children: dict = {}
        self.obs_list: list[ObsNode] = []
        self.prefix_stats = prefix_stats  # HPW: the [n, q] cells of this action's discrete prefixes
        self.bonus: float | None = None  # expected belief-dependent reward, computed on first visit
        self.m_total = 0  # sum of the children's generation counts M(hao)

    def add_observation(self, obs) -> "ObsNode":
        node = ObsNode(obs)
        self.obs_children[obs] = node
        self.obs_list.append(node)
        return node

    def pick_observation(self, rng) -> "ObsNode":
        """An existing child drawn in proportion to how often it was generated, M(hao)."""
        x = rng.random() * self.m_total
        for o in self.obs_list:
            x -= o.m
            if x < 0:
                return o
        return self.obs_list[-1]


class ObsNode(BeliefNode):
    """A history hao with its weighted particles (s', r, done)."""

    __slots__ = ("obs", "m", "states", "rewards", "dones", "cum_w")

    def __init__(self, obs) -> None:
        super().__init__()
        self.obs = obs
        self.m = 0
        self.states: list = []
        self.rewards: list[float] = []
        self.dones: list[bool] = []
        self.cum_w: list[float] = []

    def push(self, state, reward: float, done: bool, weight: float) -> None:
        self.states.append(state)
        self.rewards.append(reward)
        self.dones.append(done)
        self.cum_w.append((self.cum_w[-1] if self.cum_w else 0.0) + weight)

    def sample_particle(self, rng) -> tuple:
        """A stored (s', r, done) drawn by weight (uniformly if every weight underflowed to 0)."""
        total = self.cum_w[-1]
        if total > 0.0:
            i = bisect.bisect_right(self.cum_w, rng.random() * total)
            i = min(i, len(self.states) - 1)
        else:
            i = min(int(rng.random() * len(self.states)), len(self.states) - 1)
        return self.states[i], self.rewards[i], self.dones[i]


def _ucb_pick(children, parent_n: int, c: float, q_of, n_of):
    """Argmax of UCB (eq. 10) over ``children``; an untried child is taken first."""
    log_n = math.log(parent_n) if parent_n > 0 else 0.0
    best, best_score = None, -math.inf
    for child in children:
        n = n_of(child)
        if n == 0:
            return child
        score = q_of(child) + c * math.sqrt(log_n / n)
        if score > best_score:
            best, best_score = child, score
    return best


def with_repeat(action: tuple, repeats: tuple[int, ...], steps_left: int, rng, first: bool) -> tuple:
    """``action`` with a repeat count drawn uniformly from ``repeats`` (k = 1 for a node's ``first`` child of
    its kind), capped at the ``steps_left`` below this node; k = 1 gives the plain action."""
    if first or len(repeats) == 1:
        return action
    k = min(repeats[int(rng.random() * len(repeats))], steps_left)
    return Macro(action, k) if k > 1 else action


def select_action(search, node: BeliefNode, rng, steps_left: int = 1 << 30) -> ActionNode:
    """Choose an action child of ``node`` by the search's strategy, creating children as widening allows.

    ``steps_left``: model steps the simulation may still take below ``node`` (caps a macro's repeat count).
    """
    cfg = search.config
    repeats = search.repeats
    if cfg.hpw:
        return _select_hpw(search, node, rng, steps_left)
    if not search.action_widening:
        if not node.actions:
            node.actions = [ActionNode(a) for a in search.all_actions]
            if len(repeats) > 1 and search.repeat_all:  # finite schema: every (action, k), k capped
                pairs = {Macro(a, min(k, steps_left)) for a in search.all_actions for k in repeats[1:]}
                node.actions += [ActionNode(m) for m in sorted(pairs, key=repr) if m.repeat > 1]
    elif len(node.actions) <= cfg.k_action * node.n ** cfg.alpha_action:
        action = search.schema.sample(rng)
        if search.repeat_all or len(action) > len(search.schema.discrete):  # parameterized, or every action
            action = with_repeat(action, repeats, steps_left, rng, not node.actions)
        if action not in node.action_index:
            node.action_index[action] = child = ActionNode(action)
            node.actions.append(child)
    return _ucb_action(node.actions, node.n, search.c)


def _ucb_action(children: list[ActionNode], parent_n: int, c: float) -> ActionNode:
    """``_ucb_pick`` over action nodes, inlined: this runs once per tree step."""
    log_n = math.log(parent_n) if parent_n > 0 else 0.0
    best, best_score = None, -math.inf
    for child in children:
        n = child.n
        if n == 0:
            return child
        score = child.q + c * math.sqrt(log_n / n)
        if score > best_score:
            best, best_score = child, score
    return best


def _select_hpw(search, node: BeliefNode, rng, steps_left: int) -> ActionNode:
    """Algorithm 3: each discrete choice by UCB over partial prefixes, then widened continuous parameters."""
    schema, cfg = search.schema, search.config
    if node.hpw is None:
        node.hpw = {}
    table = node.hpw
    prefix: tuple = ()
    parent_n = node.n
    cells = []
    for choice in schema.discrete:
        options = [prefix + (opt,) for opt in choice.options]
        for p in options:
            if p not in table:
                table[p] = [0, 0.0]
        prefix = _ucb_pick(options, parent_n, search.c, lambda p: table[p][1], lambda p: table[p][0])
        cells.append(table[prefix])
        parent_n = table[prefix][0]
    key = ("continuous", prefix)
    children = table.setdefault(key, [])
    params = bool(schema.params(prefix))
    repeats = params or search.repeat_all  # k rides along with continuous parameters (or on every action)
    widens = params or (repeats and len(search.repeats) > 1)  # the repeat count is one more parameter
    if not children or (widens and len(children) <= cfg.k_action * parent_n ** cfg.alpha_action):
        action = prefix + schema.sample_continuous(prefix, rng)
        if repeats:
            action = with_repeat(action, search.repeats, steps_left, rng, not children)
        if params or action not in node.action_index:  # a parameterless (prefix, k) is kept once
            child = ActionNode(action, prefix_stats=cells)
            node.action_index[action] = child
            children.append(child)
            node.actions.append(child)
    return _ucb_action(children, parent_n, search.c)


def most_visited(root: BeliefNode, num_choices: int) -> ActionNode:
    """The root's most simulated action (ties by value). Under HPW the discrete prefix is chosen first by its
    own visit count, so a controller whose visits are spread over many continuous children still counts
    as a whole."""
    key = lambda a: (a.n, a.q)  # noqa: E731
    if root.hpw:
        prefixes = [p for p in root.hpw if p and p[0] != "continuous" and len(p) == num_choices]
        prefix = max(prefixes, key=lambda p: tuple(root.hpw[p]))
        children = [a for a in root.hpw.get(("continuous", prefix), []) if a.n > 0]
        if children:
            return max(children, key=key)
    return max((a for a in root.actions if a.n > 0), key=key)


def lower_confidence_best(node: BeliefNode, c: float) -> ActionNode:
    """The child of ``node`` with the highest q - c sqrt(log N / n) (ties by visits): the mirror of the UCB
    that chose them, so a child tried once or twice must beat well-tried siblings by its whole
    exploration margin before it is committed to."""
    log_n = math.log(node.n) if node.n > 1 else 0.0
    return max((a for a in node.actions if a.n > 0), key=lambda a: (a.q - c * math.sqrt(log_n / a.n), a.n))


def tree_stats(root: BeliefNode) -> dict[str, Any]:
    """Counts for ``plan()`` info: tree size, root visit counts and value estimates."""
    size, stack = 0, [root]
    while stack:
        node = stack.pop()
        size += 1
        for a in node.actions:
            stack.extend(a.obs_list)
    return {
        "tree_size": size,
        "visits": {repr(a.action): a.n for a in root.actions},
        "q_values": {repr(a.action): a.q for a in root.actions},
    }
