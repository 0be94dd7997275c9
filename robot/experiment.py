"""One judged manipulation episode from scratch: object, world, views, belief, task, domain, judge.

The object of episode ``e`` is the generator's seed ``object_seed + e`` of the task's family (held-out
seeds by default: the detector trains on seeds below 100000). The belief is either the detector's
(``perception.belief.build``, with the configured noise) or the oracle's (truth plus structured errors,
the perception-free ablation). The target link is drawn among the true links of the task's kind that some
candidate link of the belief covers (the largest such candidate when several cover it; never a knob, button
or rack: ``ObjectDescription.target_joints``); a target no candidate covers is a perception miss. A real
object (``object_folder``, a real-size copy) replaces the generated one.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from perception.assets.generator import generate_object
from perception.assets.layout import GeneratorConfig
from perception.assets.loader import load_partnet_mobility
from perception.belief.oracle import OracleConfig, oracle_belief
from perception.belief.particles import KinematicBelief
from perception.world.camera import CameraConfig, HeadCamera
from perception.world.scene import CabinetWorld, SceneConfig
from perception.world.views import sample_view
from robot.config import ManipulationConfig
from robot.domain import ManipulationPOMDP
from robot.judge import JUDGE_SCENE, SapienJudge, candidate_link_names
from robot.tasks import Task, get_task


@dataclass(frozen=True)
class EpisodeSetupConfig:
    """Where an episode's object and belief come from."""

    object_seed: int = 100000
    """Generator seed of episode 0's object; episode e uses object_seed + e."""
    belief: str = "oracle"
    """oracle (truth + structured errors) or detector (the trained detector with its noise model)."""
    camera: CameraConfig = field(default_factory=lambda: CameraConfig(width=128, height=128))
    oracle: OracleConfig = field(default_factory=OracleConfig)
    scene: SceneConfig = field(default_factory=lambda: JUDGE_SCENE)
    """The judge's world (``judge.JUDGE_SCENE``: parts held still at rest that open for a pull along their
    joint), not the render stage's ``SceneConfig()``."""

    def __post_init__(self) -> None:
        if self.belief not in ("oracle", "detector"):
            raise ValueError(f"EpisodeSetupConfig.belief={self.belief!r}, expected oracle or detector")


@dataclass
class EpisodeSetup:
    world: CabinetWorld
    belief: KinematicBelief
    domain: ManipulationPOMDP
    judge: SapienJudge
    target_link_name: str | None
    closest_particle: int | None


class PerceptionMiss(RuntimeError):
    """The belief has no candidate link on the task's target (nothing to plan with)."""


FRONT_VIEW = CameraConfig(width=128, height=128, distance=(1.65, 1.65), azimuth_deg=(0.0, 0.0),
                          elevation_deg=(25.0, 25.0), target_jitter=0.0)
"""The head camera straight in front of the object at the middle of the views' distances and elevations."""


def has_task_target(task: Task, desc) -> bool:
    """Whether ``desc`` has a link ``task`` may target (always, for a task without a target)."""
    return not task.has_target or bool(desc.target_joints(task.target_joint))


def shows_task_target(task: Task, desc, min_pixels: int = 10) -> bool:
    """``has_task_target``, and a frontal view (``FRONT_VIEW``) of the closed object shows one of those links
    with ``min_pixels`` or more: a drawer behind a closed door (45213's) is no Open Drawer target."""
    if not task.has_target:
        return True
    links = {j.child for j in desc.target_joints(task.target_joint)}
    if not links:
        return False
    world = CabinetWorld(desc, SceneConfig(render=True))
    camera = HeadCamera(world.scene, FRONT_VIEW)
    camera.set_pose(sample_view(world, FRONT_VIEW, np.random.default_rng(0)))
    ids = camera.capture().entity_ids
    return any(int((ids == i).sum()) >= min_pixels for i, name in world.segmentation_ids().items() if name in links)


def object_description(task: Task, seed: int, objects_dir: Path):
    """The generated object of ``task``'s family with generator seed ``seed``, written under ``objects_dir``."""
    return load_partnet_mobility(generate_object(GeneratorConfig(family=task.family), seed, objects_dir))


def setup_episode(task_name: str, episode: int, setup: EpisodeSetupConfig, domain_config: ManipulationConfig,
                  objects_dir: Path, rng: np.random.Generator, belief_builder=None,
                  grasp_scorer=None, object_folder: Path | None = None) -> EpisodeSetup:
    """Build everything episode ``episode`` of task ``task_name`` (a name in ``robot.tasks.TASKS``) needs;
    ``belief_builder(world, camera, rng) -> KinematicBelief`` replaces the oracle (the detector path supplies
    one); ``grasp_scorer(frame, belief) -> (N,)`` biases the pulls' grasps (the affordance model);
    ``object_folder``: the episode's object (a belief file's, or a real-size copy) instead of the generated one."""
    task = get_task(task_name)
    desc = (object_description(task, setup.object_seed + episode, objects_dir) if object_folder is None
            else load_partnet_mobility(object_folder))
    world = CabinetWorld(desc, setup.scene)
    camera = HeadCamera(world.scene, setup.camera)
    camera.set_pose(sample_view(world, setup.camera, rng))
    if belief_builder is None:
        belief = oracle_belief(world, camera.capture(), setup.oracle, rng)
    else:
        belief = belief_builder(world, camera, rng)
    frame = camera.capture()
    names = candidate_link_names(world, frame, belief)
    target_name, target = None, 0
    if task.has_target:
        targets = {j.child for j in desc.target_joints(task.target_joint)}  # no knobs, buttons or racks
        options = [(k, n) for k, n in enumerate(names) if n in targets]
        if not options:
            raise PerceptionMiss(f"{desc.name}: no candidate link covers a {task.target_joint} link ({names})")
        covered = sorted({n for _, n in options})
        target_name = covered[int(rng.integers(len(covered)))]
        sizes = belief.segments.sum(axis=1)  # duplicate candidates of one part: the largest is the target
        target = max((k for k, n in options if n == target_name), key=lambda k: sizes[k])
    config = ManipulationConfig(**{**domain_config.__dict__, "task": task.name, "target_link": target})
    scores = None if grasp_scorer is None else grasp_scorer(frame, belief)
    domain = ManipulationPOMDP(belief, config, scores)
    judge = SapienJudge(world, domain, target_name)
    closest = 0 if belief.meta.get("source") == "oracle" else None
    return EpisodeSetup(world, belief, domain, judge, target_name, closest)
