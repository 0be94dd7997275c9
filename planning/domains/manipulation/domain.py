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
  gripper; the link follows its true (state's) joint as far as it can. An Open controller drags the grasp
  point along its hypothesis' trajectory to that hypothesis' upper limit (a guarded move: it stops at the
  true joint's limit). Whatever the true joint cannot follow, beyond ``slack``, is pushed into the base
  when the hand's force limit exceeds the base's sliding friction (``mu * mass * g``).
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
from planning.domains.manipulation.kinematics import PRISMATIC, REVOLUTE, deviation, follow, move, move_along
from planning.domains.manipulation.model import ArticulatedModel

TASKS = ("shelf", "open_drawer", "open_door")
BACKENDS = ("kinematic", "physics")
PULLS = ("PullH", "PullV", "Push")
OPENS = {"OpenDrawer": PRISMATIC, "OpenDoor": REVOLUTE}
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
    pull_force: float = 30.0
    """Force limit of the hand during pulls, N: below the base's friction, so a wrong pull never drags it."""
    open_force: float = 150.0
    """Force limit of the Open controllers, N: enough for a stiff drawer, above the base's friction."""
    base_mass: float = 6.5
    """Mass of the object, kg: the median of the generated cabinets at the world's 250 kg/m^3 (4.2-15.3 kg over
    drawers/doors seeds 0-3 and drawers 5); it sets the physics backend's weight on the table (was 12, a
    0.6 x 0.5 x 0.8 m cabinet, which made that backend miss drags of light cabinets)."""
    base_friction: float = 0.5
    """Sliding friction coefficient between base and table (the world's ``SceneConfig.friction``)."""
    slack: float = 0.03
    """Deviation the grasp absorbs without moving the base, m: the spring's stretch at the base's sliding
    friction (~30-60 N / 2000 N/m); 0.03 fits the judge best (benchmarks/manipulation_backends.py; was 0.01)."""
    base_limit: float = 0.1
    """Base motion that ends the episode with the failure reward, m (the paper's 0.1)."""
    open_fraction: float = 0.6
    """Fraction of its true range the target link must be open for Place to succeed."""
    keypoint_noise: float = 0.002
    """Std of each observed link-corner coordinate, m; also the sigma of eq. 11 in planning."""
    trajectory_points: int = 12
    """Waypoints of an Open controller's trajectory."""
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
        for name in ("pull_distance", "pull_force", "open_force", "base_mass", "base_limit", "keypoint_noise"):
            if not getattr(self, name) > 0:
                raise ValueError(f"ManipulationConfig.{name}={getattr(self, name)} must be > 0")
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

    def __init__(self, belief: KinematicBelief, config: ManipulationConfig = ManipulationConfig()):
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
        self.action_schema = ActionSchema((DiscreteChoice("controller", options),), continuous)
        self._weights = belief.weights()
        self._cum = np.cumsum(self._weights)
        self._drags = {"pull": config.pull_force > config.friction_force,
                       "open": config.open_force > config.friction_force}
        self._log_norm = -math.log(config.keypoint_noise * math.sqrt(2 * math.pi))
        self._physics = None
        if config.backend == "physics":  # imported here: the physics backend imports this module
            from planning.domains.manipulation.physics_backend import PhysicsBackend
            self._physics = PhysicsBackend(self.model, config)

    # --- the generative model ------------------------------------------------------------------------
    def sample_initial_state(self, rng) -> tuple:
        """A particle drawn by weight, at its observed joint values, hand empty, base unmoved."""
        i = min(int(np.searchsorted(self._cum, rng.random() * self._cum[-1])), len(self._cum) - 1)
        return self.initial_state(i)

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
        qk, c = q[link], model.current[i, link]
        if controller in OPENS:
            point = move(true, qk - c, model.default_grasp[link][None])[0]
            j, plan = model.controller_joint(OPENS[controller], link, params[0])
            start = model.current[j, link] if j >= 0 else plan.lower  # the controller assumes it starts closed
            stroke = np.linspace(0.0, max(plan.upper - start, 0.0), cfg.trajectory_points + 1)[1:]
            gap, value = deviation(true, qk, point, move_along(plan, stroke, point))
            return value, max(gap - cfg.slack, 0.0) if self._drags["open"] else 0.0
        point = move(true, qk - c, model.grasp_point(link, params[0], params[1])[None])[0]
        normal = model.normals[link]
        if controller == "PullH":
            d = np.array([normal[0], normal[1], 0.0])
            d = d / max(np.linalg.norm(d), 1e-9)
        elif controller == "PullV":
            d = np.array([0.0, 0.0, -1.0])
        else:
            d = -normal
        target = point + cfg.pull_distance * d
        if self._drags["pull"]:
            gap, value = deviation(true, qk, point, target[None])
            return value, max(gap - cfg.slack, 0.0)
        return float(follow(true, qk, point, target[None])[0]), 0.0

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
