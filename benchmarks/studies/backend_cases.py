"""Fixed cases on which the dynamics backends are compared with the judge (SAPIEN on the TRUE object).

An object (a generated family/seed) stands in a rendered ``CabinetWorld`` built with the judged episodes'
``judge.JUDGE_SCENE`` (so the benchmark judges the same world); one front view gives an oracle
belief whose particles are: 0 the truth, then the truth with each candidate link's axis tilted by each of
``TILTS_DEG`` (alternating sign), then every link type-flipped (a drawer as a door, a door as a drawer).
A case is one action from the rest state: an Open controller executing one particle's hypothesis of a
link, or a pull at the centre of a link's face. Each case is run by the judge (true physics) and by a
backend on the truth particle (particle 0), so any disagreement is the backend's model error, not the
belief's. World frame, metres, radians.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from perception.assets import load_partnet_mobility
from perception.assets.generator import generate_object
from perception.assets.layout import GeneratorConfig
from perception.belief.oracle import OracleConfig, oracle_belief
from perception.belief.particles import KinematicBelief
from perception.world.camera import CameraConfig, HeadCamera, look_at
from perception.world.scene import CabinetWorld, SceneConfig
from perception.world.views import front_direction, object_bounds
from robot.config import ManipulationConfig
from robot.domain import OPENS, PULLS, ManipulationPOMDP
from robot.judge import JUDGE_SCENE, SapienJudge
from robot.kinematics import PRISMATIC, REVOLUTE, rotation
from robot.model import ArticulatedModel

TILTS_DEG = (10.0, 20.0, 30.0, 40.0)
"""Axis errors of the tilted particles, degrees (signs alternate: +10, -20, +30, -40)."""
VIEW_ELEVATION_DEG = 25.0
"""Elevation of the belief's (and judge's) camera above the object's centre, degrees."""


@dataclass
class JudgedObject:
    """A true object in its world, the judge watching it, and the domain over its variant belief."""

    name: str
    world: CabinetWorld
    domain: ManipulationPOMDP
    judge: SapienJudge
    rest_state: bytes
    joint_of_link: list[int]
    """Per candidate link, the index of its true joint in ``world.joint_names``."""
    particle_names: list[str]


@dataclass(frozen=True)
class Case:
    """One action from the rest state, with a label saying which hypothesis it executes."""

    action: tuple
    link: int
    label: str


@dataclass(frozen=True)
class CaseResult:
    """Final joint value of the acted-on link (m or rad) and base displacement (m) per executor."""

    case: Case
    revolute: bool
    judge: tuple[float, float]
    kinematic: tuple[float, float]
    physics: tuple[float, float] | None
    seconds: dict


def _tilted(axis: np.ndarray, normal: np.ndarray, degrees: float) -> np.ndarray:
    """``axis`` (3,) rotated by ``degrees``: about the vertical when the axis is horizontal (a drawer's
    slide, a flap's hinge), else about the face's horizontal ``normal`` (a side door's hinge leans)."""
    about = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.7 else normal / np.linalg.norm(normal)
    return rotation(about, np.deg2rad(degrees)) @ axis


def variant_belief(truth: KinematicBelief, flipped: KinematicBelief, normals: list[np.ndarray],
                   tilts_deg: tuple[float, ...] = TILTS_DEG) -> KinematicBelief:
    """Particles [truth, each tilt (degrees, alternating sign) of every link's axis, every link flipped];
    ``truth`` / ``flipped``: oracle beliefs whose particle 0 is the truth / particle 1 is every link
    type-flipped; ``normals`` (K of (3,)) the links' face normals."""
    rows = [dict(joint_type=truth.joint_type[0], axis=truth.axis[0], origin=truth.origin[0], lower=truth.lower[0],
                 upper=truth.upper[0], current=truth.current[0])]
    for n, deg in enumerate(tilts_deg):
        sign = 1.0 if n % 2 == 0 else -1.0
        axis = np.stack([_tilted(a, normals[k], sign * deg) for k, a in enumerate(truth.axis[0])])
        rows.append({**rows[0], "axis": axis})
    rows.append(dict(joint_type=flipped.joint_type[1], axis=flipped.axis[1], origin=flipped.origin[1],
                     lower=flipped.lower[1], upper=flipped.upper[1], current=flipped.current[1]))
    stack = {name: np.stack([r[name] for r in rows]) for name in rows[0]}
    return KinematicBelief(truth.points, truth.segments, truth.labels, log_weights=np.zeros(len(rows)),
                           intrinsics=truth.intrinsics, extrinsics=truth.extrinsics, image_size=truth.image_size,
                           meta=truth.meta, **stack)


def front_view(world: CabinetWorld, camera: CameraConfig) -> tuple:
    """A camera pose in front of the object, ``VIEW_ELEVATION_DEG`` up, far enough to see all of it."""
    lo, hi = object_bounds(world)
    centre, front = (lo + hi) / 2, front_direction(world)
    distance = max(1.6, 1.2 * float(np.linalg.norm(hi - lo)) / 2 / np.sin(np.deg2rad(camera.fovy_deg) / 2))
    el = np.deg2rad(VIEW_ELEVATION_DEG)
    return look_at(centre + distance * (np.cos(el) * front + np.sin(el) * np.array([0.0, 0.0, 1.0])), centre)


def judged_object(family: str, seed: int, root: str | Path, config: ManipulationConfig = ManipulationConfig(),
                  camera: CameraConfig = CameraConfig(), scene: SceneConfig = JUDGE_SCENE,
                  tilts_deg: tuple[float, ...] = TILTS_DEG) -> JudgedObject:
    """Generate ``family``/``seed`` under ``root`` (cached), render its front view, build the variant belief,
    the domain over it and the judge. The belief's draws are fixed (oracle streams seeded by ``seed``)."""
    desc = load_partnet_mobility(generate_object(GeneratorConfig(family=family), seed, root))
    world = CabinetWorld(desc, scene)
    head = HeadCamera(world.scene, camera, "belief")
    head.set_pose(front_view(world, camera))
    frame = head.capture()
    truth = oracle_belief(world, frame, OracleConfig(num_particles=1), np.random.default_rng(seed))
    flipped = oracle_belief(world, frame, OracleConfig(num_particles=2, keep_true=0.0, type_flip=1.0),
                            np.random.default_rng(seed))
    belief = variant_belief(truth, flipped, ArticulatedModel(truth).normals, tilts_deg)
    domain = ManipulationPOMDP(belief, config)
    judge = SapienJudge(world, domain, None)
    joints = [jt.child for jt in desc.movable_joints]
    names = ["truth"] + [f"tilt{'+' if n % 2 == 0 else '-'}{d:g}" for n, d in enumerate(tilts_deg)] + ["flip"]
    return JudgedObject(desc.name, world, domain, judge, world.scene.physx_system.pack(),
                        [joints.index(name) for name in belief.meta["links"]], names)


def fixed_cases(obj: JudgedObject, links: list[int],
                grasps: list[tuple[float, float]] = ((0.5, 0.5),)) -> list[Case]:
    """Per link in ``links``: an Open executing each particle's hypothesis of it, then PullH / PullV / Push
    at each of the face coordinates ``grasps`` (labelled with the cell unless it is the centre)."""
    model, out = obj.domain.model, []
    for k in links:
        for i, name in enumerate(obj.particle_names):
            kind = model.joints[i][k].kind
            if kind not in (PRISMATIC, REVOLUTE):
                continue
            controller = next(c for c, v in OPENS.items() if v == kind)
            out.append(Case((f"{controller}:{k}", model.controller_param(kind, k, i)), k, f"{controller}:{name}"))
        for grasp in grasps:
            tag = "" if tuple(grasp) == (0.5, 0.5) else f"@{grasp[0]:g},{grasp[1]:g}"
            out.extend(Case((f"{p}:{k}",) + tuple(grasp), k, p + tag) for p in PULLS)
    return out


def run_case(obj: JudgedObject, case: Case, physics=None) -> CaseResult:
    """Execute ``case`` in the judge (from the rest state) and by each backend on particle 0."""
    domain, world = obj.domain, obj.world
    controller = case.action[0].split(":")[0]
    q0 = domain.initial_state(0)[1]
    seconds = {}
    world.scene.physx_system.unpack(obj.rest_state)
    t = time.perf_counter()
    outcome = obj.judge.execute(case.action)
    seconds["judge"] = time.perf_counter() - t
    judge = (float(outcome.joint_positions[obj.joint_of_link[case.link]]), float(outcome.base_displacement))
    world.scene.physx_system.unpack(obj.rest_state)
    t = time.perf_counter()
    kinematic = domain._outcome(0, q0, controller, case.link, case.action[1:])
    seconds["kinematic"] = time.perf_counter() - t
    result = None
    if physics is not None:
        t = time.perf_counter()
        result = physics.outcome(0, q0, controller, case.link, case.action[1:])
        seconds["physics"] = time.perf_counter() - t
    revolute = domain.model.joints[0][case.link].kind == REVOLUTE
    return CaseResult(case, revolute, judge, tuple(float(v) for v in kinematic), result, seconds)
