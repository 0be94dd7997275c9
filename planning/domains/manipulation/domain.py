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
- Target: shelf -- an open compartment (Place always succeeds when holding); open_drawer / open_door --
  the compartment behind candidate link ``target_link``, reachable once it is open by ``open_fraction`` of
  its true range.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.belief.particles import KinematicBelief
from planning.core.pomdp import DomainInfo, StepResult, validate_horizon
from planning.core.spaces import Action, ActionSchema, ContinuousParam, DiscreteChoice
from planning.domains.manipulation.base_geometry import base_box
from planning.domains.manipulation.controllers import OPENS, PULLS, drag_plan
from planning.domains.manipulation.kinematics import (PRISMATIC, REVOLUTE, compliant_pull, deviation, holding_limit,
                                                     move)
from planning.domains.manipulation.model import ArticulatedModel, ActionSampler

TASKS = ("shelf", "open_drawer", "open_door")
BACKENDS = ("kinematic", "physics")
GRAVITY = 9.81


@dataclass(frozen=True)
class ManipulationConfig:
    """Task and controller constants of the manipulation domains (forces N, lengths m)."""

    task: str = "open_drawer"
    """shelf / open_drawer / open_door."""
    target_link: int = 0
    """Candidate link closing the target compartment (ignored for shelf)."""
    pull_distance: float = 0.05
    """How far a pull / push drags its grasp point, m: enough to see the joint, far below base_limit."""
    pull_force: float = 15.0
    """Force limit of the hand during pulls, N: below the lightest generated cabinet's sliding friction (4.2 kg
    x 0.5 x g = 20.6 N), so a pull never drags the base. At 30 N, pulls near a door's hinge slid light
    cabinets by ~3 cm in the judge, every particle's predicted cloud missed by that much, and the update
    favoured whichever hypothesis moved most (a drawer slide on a door: the -10s of the first open_door run);
    15 N still opens generated doors by 0.14-0.28 rad and drawers by ~5 cm per pull (held at 0.5 N m)."""
    open_force: float = 300.0
    """Force limit of the Open controllers' arm, N: far above any generated cabinet's sliding friction
    (20-75 N), so a wrong trajectory drags the base; at 200 N the judge drags the same 24 of the 108 benchmark
    cases (was 150 N on a soft spring, which dragged a base past 0.1 m only 60-90 degrees off)."""
    open_stiffness: float = 10000.0
    """Stiffness of the Open controllers' arm, N/m: a stiff trajectory, not a soft spring (its lag at a 30-60 N
    friction load is 3-6 mm; the pulls keep ``DragConfig``'s 2000 N/m). The stiffest the explicit 1/240 s
    step integrates on the lightest generated door (0.12 kg, grasped at its face centre: k dt^2 / m_eff ~ 1.1;
    at 20000 N/m it alternates step to step with a growing amplitude). 8000 / 20000 N/m agree with the
    judge within a case of 10000. Unstable at the physics backend's optional 1/60 s step."""
    open_damping: float = 30.0
    """Damping of the Open controllers' arm, N s/m: 50 made that lightest door alternate step to step
    (c dt / m_eff ~ 1.3); 30 keeps it below 1."""
    open_rotational_stiffness: float = 300.0
    """Rotational stiffness of the Open controllers' grasp, N m/rad (0: a point grasp): an arm holds the handle
    and turns it with the hypothesis. With a point grasp the cabinet yawed about the handle and absorbed a
    wrong drawer trajectory (a 40-degree tilt moved the base 0.05-0.08 m, ~0.45 x the deviation); held, it
    slides by the deviation less 1-5 cm. About the grasped link's own hinge the gain is capped for the link's
    inertia (``perception.world.gripper.HINGE_STIFFNESS_STEP``). Kinematic-backend outcome agreement over the
    216 benchmark cases (drawers/doors seeds 0-6): 0.88 / 0.926 / 0.90 at 100 / 300 / 1000 N m/rad."""
    open_rotational_damping: float = 1.0
    """Rotational damping of the Open controllers' grasp, N m s/rad."""
    open_torque: float = 80.0
    """Torque limit of the Open controllers' grasp, N m (a strong arm's shoulder joint): at 20 N m the heavier
    drawers 4/5 cabinets still yawed 7-12 degrees under a tilted drawer trajectory, at 80 N m 3-6. Outcome
    agreement over the 216 benchmark cases at 20 / 40 / 80 N m: kinematic 0.912 / 0.926 / 0.926, physics
    0.940 / 0.963 / 0.954 (40 and 80 differ by two cases)."""
    hold_force: float = 0.5
    """Limit of the drive that holds each joint of the judged world still, N (drawers) / N m (doors): the
    judge's ``judge.JUDGE_SCENE.hold_force_limit``, a world constant like gravity. A pull moves a part only
    where its force beats it (``kinematics.compliant_pull``)."""
    joint_friction: float = 0.02
    """Effective friction coefficient of the judged world's joints: a pulled joint also resists with this
    times the force it bears. The world's PhysX coefficient is 0.05 (``SceneConfig.joint_friction``), but its
    effect on pulls is smaller: 15 N pulled 6.6 cm from a door's hinge (0.99 N m against the 0.5 N m hold)
    turns it 0.03 rad in the judge, 0.53 rad with the world's friction off (the frictionless model: 0.534).
    Fit on the doors seeds 0-3 pulls (15 grasps x 3 pulls x 12 links, not Table I's held-out objects): mean
    |judge - model| 0.0055 / 0.0034 / 0.0055 / 0.017 rad at 0 / 0.02 / 0.03 / 0.05."""
    hold_gravity_factor: float = 1.5
    """The world raises a joint's holding limit to this multiple of its link's largest gravity load (so a flap
    stays where it is set): ``perception.world.scene.CabinetWorld``'s rule."""
    part_density: float = 250.0
    """Density of the object's parts, kg/m^3 (the world's ``SceneConfig.density``): with ``part_thickness``
    and a link's observed face it gives the link's mass, hence a flap's weight and holding limit."""
    part_thickness: float = 0.0185
    """Thickness of a moving part behind its observed face, m: the mean of the generator's 0.012-0.025 m wall
    (``GeneratorConfig.wall``), which a front view does not see. With it the observed faces of doors seeds 0-7
    weigh 0.8-1.5x the true links (the face areas agree within 10%; the walls vary)."""
    base_mass: float = 6.5
    """Mass of the object, kg: the median of the generated cabinets at the world's 250 kg/m^3 (4.2-15.3 kg over
    drawers/doors seeds 0-3 and drawers 5); it sets the physics backend's weight on the table (was 12, a
    0.6 x 0.5 x 0.8 m cabinet, which made that backend miss drags of light cabinets)."""
    base_friction: float = 0.5
    """Sliding friction coefficient between base and table (the world's ``SceneConfig.friction``)."""
    slack: float = 0.04
    """Deviation the hand absorbs without moving the base, m. With the stiff rigid-grasp Opens the judge's base
    moves the kinematic deviation less a median 2 cm on drawers (seeds 0-3; 5 cm on the heavier seeds 4-6:
    friction lag, a few degrees of yaw); 0.04 gave the best outcome-class agreement on both sets
    (benchmarks/manipulation_backends.py; was 0.03 for the 2000 N/m Open spring, 0.01 before)."""
    base_limit: float = 0.1
    """Base motion that ends the episode with the failure reward, m (the paper's 0.1)."""
    open_fraction: float = 0.6
    """Fraction of its true range the target link must be open for Place to succeed."""
    keypoint_noise: float = 0.002
    """Std of each observed link-corner coordinate, m; also the sigma of eq. 11 in planning."""
    trajectory_points: int = 12
    """Waypoints of an Open controller's trajectory."""
    affordance_mix: float = 0.7
    """With affordance scores given, the fraction of pull grasps drawn from the heatmap (the rest uniform)."""
    discount: float = 0.95
    max_steps: int = 10
    backend: str = "kinematic"
    """Dynamics of pulls and Opens: ``kinematic`` (analytic, this module) or ``physics`` (each particle built as
    a SAPIEN articulation, ``physics_backend``; 25-150x slower, see benchmarks/manipulation_backends.py)."""

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise ValueError(f"ManipulationConfig.task={self.task!r}, expected one of {TASKS}")
        if self.backend not in BACKENDS:
            raise ValueError(f"ManipulationConfig.backend={self.backend!r}, expected one of {BACKENDS}")
        for name in ("pull_distance", "pull_force", "open_force", "open_stiffness", "base_mass", "base_limit",
                     "keypoint_noise"):
            if not getattr(self, name) > 0:
                raise ValueError(f"ManipulationConfig.{name}={getattr(self, name)} must be > 0")
        for name in ("open_damping", "open_rotational_stiffness", "open_rotational_damping", "open_torque",
                     "hold_force", "joint_friction", "hold_gravity_factor", "part_density", "part_thickness"):
            if getattr(self, name) < 0:
                raise ValueError(f"ManipulationConfig.{name}={getattr(self, name)} must be >= 0")
        if not 0 < self.open_fraction <= 1:
            raise ValueError(f"ManipulationConfig.open_fraction={self.open_fraction} must be in (0, 1]")
        validate_horizon(self.task, self.discount, self.max_steps)

    @property
    def friction_force(self) -> float:
        """The base's sliding friction, N."""
        return self.base_friction * self.base_mass * GRAVITY


class ManipulationPOMDP:
    """One object's manipulation task over a ``KinematicBelief``; see the module task sheet."""

    static_latent = True

    def __init__(self, belief: KinematicBelief, config: ManipulationConfig = ManipulationConfig(),
                 grasp_scores: np.ndarray | None = None):
        """grasp_scores: optional (N,) affordance of each belief point; biases the pulls' grasp sampling."""
        self.config, self.model = config, ArticulatedModel(belief)
        k = self.model.num_links
        if config.task != "shelf" and not 0 <= config.target_link < k:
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
        if config.backend == "physics":  # imported here: the physics backend imports this module
            from planning.domains.manipulation.physics_backend import PhysicsBackend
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

    def initial_state(self, i: int) -> tuple:
        return (i, tuple(float(v) for v in self.model.current[i]), False, 0.0, False)

    def is_terminal(self, state) -> bool:
        return state[4]

    def target_open(self, state) -> bool:
        """Whether the target compartment can take the object in ``state``."""
        if self.config.task == "shelf":
            return True
        i, q, k = state[0], state[1], self.config.target_link
        joint = self.model.joints[i][k]
        return joint.upper > joint.lower and q[k] >= joint.lower + self.config.open_fraction * (joint.upper - joint.lower)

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
