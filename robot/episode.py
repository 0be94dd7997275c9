"""One manipulation episode: plan on the particle belief, act in the true SAPIEN world, update on its cloud."""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from planning.core.belief import ParticleBelief
from robot.cloud_update import CloudUpdater
from robot.domain import ManipulationPOMDP
from robot.judge import SapienJudge


@dataclass
class JudgedEpisode:
    """Outcome of one judged episode; returns are discounted by the domain's gamma."""

    discounted_return: float = 0.0
    undiscounted_return: float = 0.0
    steps: int = 0
    success: bool = False
    dragged: bool = False
    actions: list = field(default_factory=list)
    rewards: list = field(default_factory=list)
    base_displacements: list = field(default_factory=list)
    true_particle_weight: list = field(default_factory=list)
    """Posterior weight of the particle closest to the truth after each step (when known)."""
    planning_seconds: list = field(default_factory=list)
    update_seconds: list = field(default_factory=list)
    frames: list = field(default_factory=list)
    depletions: int = 0
    refits: int = 0
    """Updates that replaced hypotheses by a pull's fitted motion (``CloudUpdater.motion_fit``)."""


LOSS_REASONS = ("perception_miss", "drag", "opened_not_placed", "wrong_open", "no_open_tried", "out_of_steps")
"""Why an episode was lost: no candidate on the target; the base dragged; the target opened but the object
never placed; an Open on the target's candidate that left it closed (a wrong hypothesis executed, or a part
the arm cannot hold); the target closed with no Open tried on it; a task without a target out of steps."""


def loss_reason(actions: list, success: bool, dragged: bool, target: int | None, target_open: bool) -> str | None:
    """One of ``LOSS_REASONS`` for a finished episode (None when it succeeded); ``target``: the target's
    candidate link index (None for a task without one); ``target_open``: the true target open at the end."""
    if success:
        return None
    if dragged:
        return "drag"
    if target_open:
        return "opened_not_placed"
    acted = [a[0].split(":")[0] for a in actions if ":" in a[0] and int(a[0].split(":")[1]) == target]
    if any(name.startswith("Open") for name in acted):
        return "wrong_open"
    return "no_open_tried" if target is not None else "out_of_steps"


def initial_belief(domain: ManipulationPOMDP) -> ParticleBelief:
    """One planning particle per kinematic hypothesis, weighted as the belief file says."""
    m = domain.model.num_particles
    return ParticleBelief([domain.initial_state(i) for i in range(m)], domain.model.belief.weights())


def run_judged_episode(domain: ManipulationPOMDP, planner, judge: SapienJudge, agent_rng: np.random.Generator,
                       updater: CloudUpdater | None = None, keep_frames: bool = False,
                       closest_particle: int | None = None, observation=None, motion_fit=None) -> JudgedEpisode:
    """Plan, act in ``judge``, update, until done or the domain's ``max_steps``; ``observation`` and
    ``motion_fit``: the ``ObservationModelConfig`` and ``MotionFitConfig`` of the default cloud updater (None:
    their defaults)."""
    if updater is None:
        extra = {name: value for name, value in (("observation", observation), ("motion_fit", motion_fit))
                 if value is not None}
        updater = CloudUpdater(domain, domain.model.belief.camera(0), judge.first.depth, **extra)
    belief, out = initial_belief(domain), JudgedEpisode()
    if keep_frames:
        out.frames.append(judge.first)
    reset = getattr(planner, "reset", None)
    if reset is not None:
        reset()
    discount = 1.0
    for _ in range(domain.info.max_steps):
        t0 = time.perf_counter()
        domain.set_belief_proposal(belief)
        action, _ = planner.plan(belief, agent_rng)
        out.planning_seconds.append(time.perf_counter() - t0)
        outcome = judge.execute(action)
        out.actions.append(action)
        out.rewards.append(outcome.reward)
        out.base_displacements.append(outcome.base_displacement)
        if keep_frames and outcome.frame is not None:
            out.frames.append(outcome.frame)
        out.discounted_return += discount * outcome.reward
        out.undiscounted_return += outcome.reward
        discount *= domain.info.discount
        out.steps += 1
        if outcome.done:
            out.success, out.dragged = outcome.reward > 0, outcome.reward < 0
            break
        t0 = time.perf_counter()
        belief, info = updater.update(belief, action, outcome.observation, agent_rng)
        out.update_seconds.append(time.perf_counter() - t0)
        out.depletions += int(info.depleted)
        out.refits += int(bool(info.refit))
        if closest_particle is not None:
            out.true_particle_weight.append(float(belief.probabilities[closest_particle]))
    return out
