"""An Open that stops short teaches the hypothesis its range (``robot.cloud_update.learn_open_limits``)."""
from __future__ import annotations

from robot.cloud_update import learn_open_limits
from robot.config import ManipulationConfig
from robot.domain import ManipulationPOMDP


def test_an_open_that_stopped_short_reads_as_open_and_is_not_opened_again(cabinet_belief):
    domain = ManipulationPOMDP(cabinet_belief(), ManipulationConfig(task="open_drawer", target_link=0))
    joint = domain.model.joints[0][0]
    stopped = joint.lower + 0.35 * (joint.upper - joint.lower)  # a shorter true travel than hypothesised
    state = (0, (stopped,) + domain.initial_state(0)[1][1:], False, 0.0, False)
    assert not domain.target_open(state)
    assert domain.heuristic_plan(state, 10)[0][0] == "OpenDrawer:0"

    learn_open_limits(domain, 0, [0.35], [state])

    assert domain.model.joints[0][0].upper == stopped
    assert domain.target_open(state)
    assert [a[0] for a in domain.heuristic_plan(state, 10)] == ["Pick", "Place"]


def test_a_link_that_did_not_move_or_went_all_the_way_keeps_its_range(cabinet_belief):
    domain = ManipulationPOMDP(cabinet_belief(), ManipulationConfig(task="open_drawer", target_link=0))
    before = [list(row) for row in domain.model.joints]
    q0 = domain.initial_state(0)[1]
    mid = (q0[0] + 0.5 * (before[0][0].upper - q0[0]),) + q0[1:]
    learn_open_limits(domain, 0, [0.0, 1.0, 1.1], [(0, q0, False, 0.0, False), (0, mid, False, 0.0, False),
                                                   (1, mid, False, 0.0, False)])
    assert [list(row) for row in domain.model.joints] == before
