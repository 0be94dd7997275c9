"""The mean-backup bias of nodes that mix continuous readings with "none" (issue 20, item 5).

At a known x = 10 on lightdark2d, moving left is (weakly) best: it starts the walk to the goal band, and
"right" wastes a step against the wall. Mean backups rank them the other way round (Q(left) ~4.3 against
Q(right) ~6.1 here). Cause: "left" observes "none", so each of its continuous children gets one belief
node, which HPW expands by trying every controller once -- "stop" included, at -10; "right" observes a
fresh continuous reading, so while observation widening is open its visits end in new leaves valued by
the rollout and rarely pay for that exploration. The mean passes the exploration's -10s up; the lower
Q(left) earns fewer visits, which keeps its children young and exploring. Max backups pass up each
belief node's best action instead, robust backups its most visited action's value: exploration drags
neither down.
"""
from __future__ import annotations

import numpy as np
import pytest

from planning.core.belief import ParticleBelief, cumulative_weights
from planning.core.random_source import FastRandom
from planning.domains import make_domain
from planning.solvers.pomcpow import POMCPOW, POMCPOWConfig
from planning.solvers.tree import ActionNode, BeliefNode
from tests.unit.search_toys import Idle


def _root_at_the_right_wall(backup: str, seed: int) -> BeliefNode:
    domain = make_domain("lightdark2d")
    ys = np.random.default_rng(10000).uniform(0.0, 9.9, 100)
    belief = ParticleBelief([(10.0, float(y), False) for y in ys], steps_left=40)
    search = POMCPOW(domain, POMCPOWConfig(hpw=True, rollout="heuristic", backup=backup))
    search._depth = 40
    rng, root = FastRandom.wrap(np.random.default_rng(seed)), BeliefNode()
    cumulative = cumulative_weights(belief.probabilities)
    for _ in range(1000):
        search._simulate(belief.particles[rng.choice_index(cumulative)], root, rng)
    return root


def _forced_stop_share(root: BeliefNode, prefix: str) -> float:
    """Share of the prefix's simulations that tried "stop" at the next belief node."""
    kids = root.hpw[("continuous", (prefix,))]
    stops = sum(o.hpw[("stop",)][0] for a in kids for o in a.obs_list if o.hpw)
    return stops / root.hpw[(prefix,)][0]


@pytest.mark.parametrize("seed", [0, 1])
def test_mean_backups_rank_right_above_left_at_the_wall_because_of_forced_exploration(seed):
    root = _root_at_the_right_wall("mean", seed)
    assert root.hpw[("left",)][1] < root.hpw[("right",)][1] - 1.0  # the bias
    assert _forced_stop_share(root, "left") > 2 * _forced_stop_share(root, "right")  # its cause


@pytest.mark.parametrize("backup", ["max", "robust"])
@pytest.mark.parametrize("seed", [0, 1])
def test_max_and_robust_backups_rank_left_first_at_the_wall(backup, seed):
    root = _root_at_the_right_wall(backup, seed)
    assert root.hpw[("left",)][1] > root.hpw[("right",)][1]
    assert root.hpw[("left",)][0] > root.hpw[("right",)][0]



@pytest.mark.parametrize("backup,expected", [("mean", 0.0), ("max", 0.9 * 10 / 3), ("robust", 0.9 * 1.0)])
def test_what_each_backup_passes_up_from_a_node_with_a_busy_and_a_lucky_action(backup, expected):
    """Below the root action A, node O holds a busy action X (10 visits, q 1) and a lucky one Y (2, q 5). One
    simulation (ucb_c 0: Y is chosen, its new return 0 brings it to 10/3) backs up into A: mean passes the
    return 0, max Y's 10/3, robust X's 1 (the most visited) -- each discounted by 0.9."""
    search = POMCPOW(Idle(), POMCPOWConfig(num_sims=1, max_depth=2, ucb_c=0.0, backup=backup))
    search._depth = 2
    root, a = BeliefNode(), ActionNode(("wait",))
    root.actions = [a]
    o = a.add_observation("o")
    o.push(0, 0.0, False, 1.0)
    o.m, a.m_total = 1, 1
    x, y = ActionNode(("wait",)), ActionNode(("wait",))
    x.n, x.q, y.n, y.q = 10, 1.0, 2, 5.0
    o.actions, o.n = [x, y], 12
    search._simulate(0, root, FastRandom.wrap(np.random.default_rng(0)))
    assert y.n == 3 and y.q == pytest.approx(10 / 3)
    assert a.q == pytest.approx(expected)
