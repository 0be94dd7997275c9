"""Shelf / Open Drawer / Open Door as generative POMDPs over a kinematic-model belief (kinematic backend).

Task sheet
----------
- State: ``(i, q, held, base, done)``: ``i`` the particle (kinematic-model hypothesis) of the object, static
  during an episode; ``q`` tuple of K joint values of the candidate links in hypothesis ``i``'s own
  parameterisation; ``held`` whether the gripper holds the small object; ``base`` how far (m) the
  object's base has been dragged; ``done``.
- Actions (one discrete choice, then the controller's parameters, so HPW applies):
  ``Pick`` / ``Place`` (the object into the target compartment); per candidate link k: ``PullH:k``,
  ``PullV:k``, ``Push:k`` with grasp (u, v) in [0, 1]^2 on the link's front face, and ``OpenDrawer:k`` /
  ``OpenDoor:k`` with u in [0, 1) choosing which prismatic / revolute hypothesis of link k the controller
  executes (a draw of u is a draw from the initial belief's hypotheses).
- Dynamics (analytic, ``kinematics``): a pull drags the grasp point ``pull_distance`` m along its direction
  (PullH: the face normal made horizontal; PullV: down; Push: into the face) with a force-limited compliant
  gripper; the link follows its true (state's) joint as far as the hand's force beats the joint's holding
  drive and the link's weight (its mass from the face's points, ``part_density`` and ``part_thickness``):
  15 N a few cm from a hinge, or on a heavy flap, turns nothing (``kinematics.compliant_pull``). An Open
  controller (a stiff arm holding the handle rigidly, ``controllers``) moves the grasp point and the link's
  orientation along its hypothesis' trajectory to that hypothesis' upper limit (a guarded move: it stops at
  the true joint's limit); the link follows its true joint to the nearest point, and the arm carries the
  whole object rigidly the rest of the way: the base moves by how far that carries its centre
  (``base_geometry``).
  Whatever the true joint cannot follow, beyond ``slack``, is pushed into the base when the hand's force
  limit exceeds the base's sliding friction (``mu * mass * g``).
- Observations: after a pull or Open, the 8 corners of the acted-on link's box (world, 24 numbers) plus
  N(0, ``keypoint_noise``^2) each; likelihood eq. 11 with H = the largest corner distance. ``held`` after
  Pick; ``placed`` / ``blocked`` after Place; ``dragged`` when the base moved too far.
- Reward: +10 when the held object is placed in the target compartment (episode ends); -10 when the base
  moved more than ``base_limit`` (episode ends); otherwise 0. Discount 0.95, at most 10 steps.
- World (the judge's, ``judge.JUDGE_SCENE``): generated cabinets stand on a 0.5 m table at 250 kg/m^3
  (median 6.5 kg); real objects (``perception.assets.real_size``) at their category's typical height (e.g.
  0.9 m storage furniture, 0.75 m tables) on the floor, weighing 6.5 kg in all, so ``base_limit`` means the
  same on both. Friction 0.5 (object, table, floor); joint friction 0.05; every joint held where it was left
  by a drive of stiffness 1e4, damping 50, force limit 0.5 N / N m (flaps: 1.5x their gravity load).
- Target: shelf -- an open compartment (Place always succeeds when holding); open_drawer / open_door --
  the compartment behind candidate link ``target_link``, reachable once it is open by ``open_fraction`` of
  its true range.
"""
from __future__ import annotations

import math
import numpy as np

from perception.belief.particles import KinematicBelief
from planning.core.pomdp import DomainInfo, StepResult
from planning.core.spaces import Action, ActionSchema, ContinuousParam, DiscreteChoice
from robot.base_geometry import base_box
from robot.config import ManipulationConfig
from robot.controllers import OPENS, PULLS, drag_plan
from robot.kinematics import PRISMATIC, REVOLUTE, compliant_pull, deviation, holding_limit, move
from robot.model import ArticulatedModel, ActionSampler
from robot.tasks import get_task


class ManipulationPOMDP:
    """One object's manipulation task over a ``KinematicBelief``; see the module task sheet."""

    static_latent = True

    def __init__(self, belief: KinematicBelief, config: ManipulationConfig = ManipulationConfig(),
                 grasp_scores: np.ndarray | None = None):
        """grasp_scores: optional (N,) affordance of each belief point; biases the pulls' grasp sampling."""
        self.config, self.model = config, ArticulatedModel(belief)
        self.task = get_task(config.task)
        k = self.model.num_links
        if self.task.has_target and not 0 <= config.target_link < k:
            raise ValueError(f"{config.task}: target_link={config.target_link} outside the belief's {k} links")
        self.info = DomainInfo(config.task, config.discount, config.max_steps, (-10.0, 10.0), True)
        options = ("Pick", "Place") + tuple(f"{c}:{j}" for j in range(k) for c in PULLS + tuple(OPENS))
        grasp = (ContinuousParam("u", 0.0, 1.0), ContinuousParam("v", 0.0, 1.0))
        hypothesis = (ContinuousParam("hypothesis", 0.0, 1.0 - 1e-9),)
        continuous = {(f"{c}:{j}",): grasp for j in range(k) for c in PULLS}
        continuous.update({(f"{c}:{j}",): hypothesis for j in range(k) for c in OPENS})
        self.sampler = ActionSampler(self.model, grasp_scores, config.affordance_mix)
        self.action_schema = ActionSchema((DiscreteChoice("controller", options),), continuous, self.sampler)
        self._weights = belief.weights()
        self._cum = np.cumsum(self._weights)
        self._drags = {"pull": config.pull_force > config.friction_force,
                       "open": config.open_force > config.friction_force}
        self._log_norm = -math.log(config.keypoint_noise * math.sqrt(2 * math.pi))
        self._base_centre = base_box(self.model)[0][:3, 3]  # where a rigid grasp's carried base is measured
        self._inertials = [self.model.link_inertial(j, config.part_density, config.part_thickness) for j in range(k)]
        self._holds = np.array([[holding_limit(self.model.joints[i][j], *self._inertials[j], config.hold_force,
                                               config.hold_gravity_factor) for j in range(k)]
                                for i in range(self.model.num_particles)]).reshape(self.model.num_particles, k)
        self._physics = None
        if config.backend == "physics":
            from robot.physics_backend import PhysicsBackend  # imports sapien: only for this backend
            self._physics = PhysicsBackend(self.model, config)

    # --- the generative model ------------------------------------------------------------------------
    def sample_initial_state(self, rng) -> tuple:
        """A particle drawn by weight, at its observed joint values, hand empty, base unmoved."""
        i = min(int(np.searchsorted(self._cum, rng.random() * self._cum[-1])), len(self._cum) - 1)
        return self.initial_state(i)

    def set_belief_proposal(self, belief) -> None:
        """Draw the Open controllers' hypotheses from ``belief`` (a ``ParticleBelief`` over this domain's
        states) from now on; the episode calls it before each decision, for every solver alike."""
        weights = np.zeros(self.model.num_particles)
        np.add.at(weights, [s[0] for s in belief.particles], belief.probabilities)
        self.sampler.set_open_weights(weights)

    def set_joint(self, i: int, link: int, joint, current: float) -> None:
        """Replace hypothesis ``i``'s joint of ``link`` (a ``kinematics.Joint``; ``current`` its value at the
        observed pose) with everything derived from it; the kinematic backend only."""
        if self._physics is not None:
            raise ValueError("ManipulationPOMDP.set_joint: the physics backend holds its own articulations")
        self.model.set_joint(i, link, joint, current)
        self._holds[i, link] = holding_limit(joint, *self._inertials[link], self.config.hold_force,
                                             self.config.hold_gravity_factor)

    def set_segment(self, link: int, mask: np.ndarray) -> None:
        """Replace ``link``'s segment (``mask`` (N,) bool over the belief's points) with everything derived
        from it: its face, grasp cells, keypoints, mass and every hypothesis' holding limit; kinematic backend."""
        if self._physics is not None:
            raise ValueError("ManipulationPOMDP.set_segment: the physics backend holds its own articulations")
        self.model.set_segment(link, mask)
        self.sampler.refresh_link(link)
        cfg = self.config
        self._inertials[link] = self.model.link_inertial(link, cfg.part_density, cfg.part_thickness)
        for i in range(self.model.num_particles):
            self._holds[i, link] = holding_limit(self.model.joints[i][link], *self._inertials[link], cfg.hold_force,
                                                 cfg.hold_gravity_factor)

    def initial_state(self, i: int) -> tuple:
        return (i, tuple(float(v) for v in self.model.current[i]), False, 0.0, False)

    def is_terminal(self, state) -> bool:
        return state[4]

    def irreversible(self, action: Action) -> bool:
        """Open controllers commit: a wrong hypothesis drags the base and ends the episode, and an opened
        part stays open; pulls, Pick and Place do not."""
        return action[0].split(":")[0] in OPENS

    def target_open(self, state) -> bool:
        """Whether the target compartment can take the object in ``state``."""
        if not self.task.has_target:
            return True
        i, q, k = state[0], state[1], self.config.target_link
        joint = self.model.joints[i][k]
        return joint.upper > joint.lower and self.task.target_open(q[k], joint.lower, joint.upper,
                                                                    self.config.open_fraction)

    def step(self, state, action: Action, rng) -> StepResult:
        i, q, held, base, done = state
        if done:
            return StepResult(state, ("done",), 0.0, True)
        name = action[0]
        if name == "Pick":
            return StepResult((i, q, True, base, False), ("held",), 0.0, False)
        if name == "Place":
            if held and self.target_open(state):
                return StepResult((i, q, False, base, True), ("placed",), 10.0, True)
            return StepResult(state, ("blocked",), 0.0, False)
        controller, link = name.split(":")
        link = int(link)
        q_new, push = self._outcome(i, q, controller, link, action[1:])
        if push > 0:
            base += push
            if base > self.config.base_limit:
                return StepResult((i, q, held, base, True), ("dragged",), -10.0, True)
        q = q[:link] + (q_new,) + q[link + 1:]
        obs = self.link_corners(i, q, link).reshape(-1)
        sigma = self.config.keypoint_noise
        noisy = tuple(float(v) + sigma * rng.standard_normal() for v in obs)
        return StepResult((i, q, held, base, False), (link,) + noisy, 0.0, False)

    def _outcome(self, i: int, q: tuple, controller: str, link: int, params: tuple) -> tuple[float, float]:
        """(new value of ``link``'s joint, base drag in m) of a pull or Open in hypothesis ``i``."""
        if self._physics is not None:
            return self._physics.outcome(i, q, controller, link, params)
        model, cfg = self.model, self.config
        true = model.joints[i][link]
        shift = q[link] - model.current[i, link]
        plan = drag_plan(model, cfg, controller, link, params, lambda p: move(true, shift, p[None])[0])
        rigid = plan.hand.rotational_stiffness > 0  # the hand also commands the link's orientation
        if self._drags["open" if controller in OPENS else "pull"]:
            rotations = plan.rotations if rigid else None
            gap, value = deviation(true, q[link], plan.point, plan.waypoints, rotations=rotations,
                                   centre=self._base_centre)
            return value, max(gap - cfg.slack, 0.0)
        if controller in OPENS:
            return deviation(true, q[link], plan.point, plan.waypoints)[1], 0.0
        return self.pull_value(i, q, link, plan.point, plan.waypoints[-1], plan.hand), 0.0

    def pull_value(self, i: int, q: tuple, link: int, point: np.ndarray, target: np.ndarray, hand) -> float:
        """Joint value of ``link`` in hypothesis ``i`` after the compliant ``hand`` (a ``DragConfig``) drags
        ``point`` (3, world, at joint values ``q``) towards ``target`` (3,): as far as its force beats the
        holding drive, the joint's friction and the link's weight (``kinematics.compliant_pull``)."""
        true = self.model.joints[i][link]
        mass, centre = self._inertials[link]
        centre = move(true, q[link] - self.model.current[i, link], centre[None])[0]
        return compliant_pull(true, q[link], point, target, hand.stiffness, hand.max_force, self._holds[i, link],
                              mass, centre, self.config.joint_friction)

    def link_corners(self, i: int, q: tuple, link: int) -> np.ndarray:
        """(8, 3) world corners of ``link``'s box at joint values ``q`` of hypothesis ``i``."""
        return move(self.model.joints[i][link], q[link] - self.model.current[i, link], self.model.keypoints[link])

    def obs_log_likelihood(self, obs, next_state, action: Action) -> float:
        """log Z(o | s', a), eq. 11 with H the largest distance between observed and predicted corners."""
        kind = obs[0]
        if isinstance(kind, str):
            expected = self._symbolic(next_state, action)
            return 0.0 if kind == expected else -math.inf
        if next_state[4]:
            return -math.inf
        predicted = self.link_corners(next_state[0], next_state[1], kind)
        h = float(np.sqrt(((np.asarray(obs[1:]).reshape(8, 3) - predicted) ** 2).sum(axis=1).max()))
        return -0.5 * (h / self.config.keypoint_noise) ** 2 + self._log_norm

    def _symbolic(self, next_state, action: Action) -> str | None:
        name = action[0]
        if next_state[4] and name not in ("Pick", "Place"):
            return "dragged"
        return {"Pick": "held", "Place": "placed" if next_state[4] else "blocked"}.get(name)

    # --- the value of knowing the model (STRUG's per-particle plans, heuristic rollouts) ----------------
    def heuristic_plan(self, state, max_steps: int) -> list[Action]:
        """With hypothesis ``i`` known: open the target with ``i``'s own joint (unless open), pick, place.

        Empty when ``i`` says the target cannot open (a fixed joint): no plan reaches the reward."""
        i, q, held, _, done = state
        if done or max_steps < 1:
            return []
        plan: list[Action] = []
        if not self.target_open(state):
            k = self.config.target_link
            kind = self.model.joints[i][k].kind
            if kind not in (PRISMATIC, REVOLUTE):
                return []
            name = "OpenDrawer" if kind == PRISMATIC else "OpenDoor"
            plan.append((f"{name}:{k}", self.model.controller_param(kind, k, i)))
        if not held:
            plan.append(("Pick",))
        plan.append(("Place",))
        return plan[:max_steps]
