"""Belief stage: V head-camera views of one object -> M particles over its kinematic model.

    python -m pipeline.belief                                          # held-out generated object (mixed, seed 100000)
    python -m pipeline.belief object=doors object.seed=100007 views=4 belief.num_particles=200
    python -m pipeline.belief object=partnet_mobility object.path=<PartNet-Mobility folder>
    python -m pipeline.belief checkpoint=<step_XXXXXXX.pt or a training run dir> belief.geometric_fraction=0

Writes ``out_dir/belief.npz`` (``perception.belief.particles.KinematicBelief``, read by the plan stage),
``out_dir/belief.png`` (the fused cloud with every particle's joint axes) and ``out_dir/belief_config.yaml``.
The object is observed closed. Random streams: ``SeedSequence([seed, object.seed]).spawn(3)`` for the views,
the detector noise and the particles, so object i of ``pipeline.belief_coverage`` is this stage's belief of
``object.seed + i``.
"""
# No ``from __future__ import annotations``: Hydra/OmegaConf read the schema annotations at runtime.
import dataclasses
import json
import logging
import time
import weakref
from pathlib import Path
from typing import Any

import hydra
import numpy as np
import torch
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

import pipeline  # noqa: F401  (registers ${repo_root:})
from pipeline.hydra_setup import dataclass_with_tuples, schema_of, write_config
from pipeline.render import CameraSchema, ObjectSchema, SceneSchema
from pipeline.train_detector import NoiseSchema, RefineSchema, refine_config
from perception.belief.config import BeliefConfig, BeliefError
from perception.detector.config import NoiseConfig
from perception.world.camera import CameraConfig, HeadCamera
from perception.world.scene import SceneConfig

log = logging.getLogger(__name__)

BeliefSchema = schema_of(BeliefConfig, "BeliefSchema", __name__)


@dataclasses.dataclass
class BeliefStageSchema:
    paths: Any = MISSING
    object: ObjectSchema = MISSING
    camera: CameraSchema = MISSING
    scene: SceneSchema = dataclasses.field(default_factory=SceneSchema)
    belief: BeliefSchema = dataclasses.field(default_factory=BeliefSchema)
    noise: NoiseSchema = dataclasses.field(default_factory=NoiseSchema)
    refine: RefineSchema = dataclasses.field(default_factory=RefineSchema)  # depth refinement of axes/origins
    checkpoint: str = MISSING  # a detector step_XXXXXXX.pt, or a training run dir (its latest checkpoint)
    views: int = 3  # V head-camera views
    seed: int = 0
    objects_dir: str = MISSING  # where generated objects are written (resumable)
    out_dir: str = MISSING
    device: str = "cpu"
    num_threads: int = 1  # torch CPU threads (see conf/train_detector.yaml)
    draw: bool = True


ConfigStore.instance().store(name="belief_schema", node=BeliefStageSchema)


def belief_config(cfg) -> BeliefConfig:
    return dataclass_with_tuples(BeliefConfig, OmegaConf.to_container(cfg.belief, resolve=True))


def noise_config(cfg) -> NoiseConfig:
    return NoiseConfig(**OmegaConf.to_container(cfg.noise, resolve=True))


def resolve_checkpoint(path: str) -> Path:
    """``path`` if it is a checkpoint file, the latest ``checkpoints/step_*.pt`` if it is a training run dir."""
    from perception.detector.checkpoint import latest_checkpoint

    p = Path(path)
    if p.is_file():
        return p
    if p.is_dir():
        found = latest_checkpoint(p)
        if found is not None:
            return found
        raise FileNotFoundError(f"checkpoint={path}: a directory without checkpoints/step_*.pt")
    raise FileNotFoundError(f"checkpoint={path}: no such file or training run directory (train one with "
                            "`python -m pipeline.train_detector`, or pass checkpoint=<step_XXXXXXX.pt>)")


def object_folder(cfg, object_seed: int) -> Path:
    """The object's PartNet-Mobility folder: generated for ``object_seed`` under ``objects_dir``, or the given one."""
    from perception.assets.generator import generate_object
    from perception.assets.layout import GeneratorConfig

    obj = OmegaConf.to_container(cfg.object, resolve=True)
    if obj["source"] == "generated":
        return generate_object(dataclass_with_tuples(GeneratorConfig, obj["generator"]), object_seed, cfg.objects_dir)
    if obj["source"] != "partnet_mobility":
        raise ValueError(f"object.source={obj['source']!r}: expected 'generated' or 'partnet_mobility'")
    if not obj["path"] or not (Path(obj["path"]) / "mobility.urdf").is_file():
        raise FileNotFoundError(f"object.path={obj['path']}: not a PartNet-Mobility folder (no mobility.urdf)")
    return Path(obj["path"]).resolve()


def streams(seed: int, object_seed: int) -> list[np.random.Generator]:
    """Views, detector-noise and particle generators of one object."""
    return [np.random.default_rng(s) for s in np.random.SeedSequence([int(seed), int(object_seed)]).spawn(3)]


class BeliefRunner:
    """Loads the detector once, then observes objects and builds their beliefs (one SAPIEN world at a time)."""

    def __init__(self, cfg):
        from perception.detector.checkpoint import detector_from, load_checkpoint, training_camera

        torch.set_num_threads(int(cfg.num_threads))
        self.cfg = cfg
        self.checkpoint = resolve_checkpoint(cfg.checkpoint)
        ckpt = load_checkpoint(self.checkpoint, device=cfg.device)
        self.model = detector_from(ckpt, self.checkpoint, cfg.device)
        self.step = int(ckpt["step"])
        self.config, self.noise = belief_config(cfg), noise_config(cfg)
        self.camera_config = dataclass_with_tuples(CameraConfig, OmegaConf.to_container(cfg.camera, resolve=True))
        size = self.model.config.image_size
        if (self.camera_config.width, self.camera_config.height) != (size, size):
            raise BeliefError(f"camera.width/height={self.camera_config.width}x{self.camera_config.height} but the "
                              f"detector {self.checkpoint} expects {size}x{size} images; set camera.width={size} "
                              f"camera.height={size}")
        check_camera(training_camera(ckpt), self.camera_config, self.checkpoint)

    def world_and_views(self, object_seed: int):
        """(world, frames, streams) of the closed object of ``object_seed`` (or the configured real folder)."""
        from perception.assets.loader import load_partnet_mobility
        from perception.belief.observe import capture_views
        from perception.world.camera import HeadCamera
        from perception.world.scene import CabinetWorld

        cfg = self.cfg
        desc = load_partnet_mobility(object_folder(cfg, object_seed))
        scene = OmegaConf.to_container(cfg.scene, resolve=True) | {"density": cfg.object.density}
        world = CabinetWorld(desc, dataclass_with_tuples(SceneConfig, scene))
        camera = HeadCamera(world.scene, self.camera_config)
        rngs = streams(cfg.seed, object_seed)
        return world, capture_views(world, camera, int(cfg.views), rngs[0]), rngs

    def detect(self, frames, rng: np.random.Generator):
        """The ``Observation`` (cloud, candidate links) of ``frames``; ``BeliefError`` where there is none."""
        from perception.belief.build import detect_links
        from perception.detector.predict import Predictor

        predictor = Predictor(self.model, frames[0].intrinsics, self.noise, self.cfg.device, refine_config(self.cfg.refine))
        return detect_links(frames, predictor, self.config, rng)

    def meta(self, object_seed: int, folder: str) -> dict:
        from perception.dataset.shards import config_hash

        c = OmegaConf.to_container(self.cfg, resolve=True)
        keyed = {k: c[k] for k in ("object", "camera", "scene", "belief", "noise", "refine", "views", "seed")}
        return {"object": {"name": c["object"]["name"], "source": c["object"]["source"], "seed": int(object_seed),
                           "folder": folder},
                "seed": int(c["seed"]), "config_hash": config_hash(keyed | {"checkpoint": str(self.checkpoint)}),
                "checkpoint": str(self.checkpoint), "checkpoint_step": self.step}


def check_camera(trained: dict | None, camera: CameraConfig, checkpoint) -> None:
    """``BeliefError`` unless ``camera`` has the field of view of the camera the detector was trained with
    (``trained``: the checkpoint's record; None for old checkpoints, which are not checked)."""
    if trained is not None and abs(float(trained["fovy_deg"]) - camera.fovy_deg) > 1e-6:
        raise BeliefError(f"camera.fovy_deg={camera.fovy_deg} but the detector {checkpoint} was trained on "
                          f"{trained['fovy_deg']} degree views; use camera=detector or camera.fovy_deg="
                          f"{trained['fovy_deg']}")


def detector_belief_builder(c: dict):
    """The plan stage's detector belief: ``builder(world, camera, rng) -> KinematicBelief``.

    c: the plan stage's resolved config (a plain dict). Reads ``detector_checkpoint`` (a file or a training
    run dir; required), ``num_particles``, and optionally ``belief_views`` (default this stage's ``views``),
    ``belief_config`` (``BeliefConfig`` overrides), ``noise`` (``NoiseConfig`` overrides), ``refine``
    (``RefineConfig`` overrides) and ``device``.
    View 0 is the camera's current pose, where the camera is left; the others are drawn from ``rng``, whose
    three spawned streams give the views, the detector noise and the particles.
    """
    from perception.belief.build import belief_from_observation, detect_links
    from perception.belief.observe import capture_views
    from perception.detector.checkpoint import detector_from, load_checkpoint, training_camera
    from perception.detector.predict import Predictor

    if not c.get("detector_checkpoint"):
        raise ValueError("belief=detector needs detector_checkpoint=<step_XXXXXXX.pt or a training run dir>")
    checkpoint = resolve_checkpoint(c["detector_checkpoint"])
    device = c.get("device", "cpu")
    ckpt = load_checkpoint(checkpoint, device=device)
    model = detector_from(ckpt, checkpoint, device)
    overrides = dict(c.get("belief_config") or {})
    if c.get("num_particles") is not None:
        overrides["num_particles"] = int(c["num_particles"])
    config = dataclass_with_tuples(BeliefConfig, dataclasses.asdict(BeliefConfig()) | overrides)
    noise = NoiseConfig(**(dataclasses.asdict(NoiseConfig()) | dict(c.get("noise") or {})))
    views = int(c.get("belief_views") or BeliefStageSchema.views)
    refine = refine_config(c.get("refine"))
    trained = training_camera(ckpt)
    extra = weakref.WeakKeyDictionary()  # world -> its second camera, made once per world

    def belief_camera(world, camera):
        """The execution camera where it is the detector's training camera (or that is unknown); otherwise a
        second camera of the training camera's config, placed at the execution camera's pose."""
        if trained is None or all(trained[k] == getattr(camera.config, k) for k in ("fovy_deg", "width", "height")):
            return camera
        if world not in extra:
            extra[world] = HeadCamera(world.scene, dataclass_with_tuples(CameraConfig, trained), name="belief")
        extra[world].set_pose(camera.camera.entity.get_pose())
        return extra[world]

    def build(world, camera, rng: np.random.Generator):
        view_rng, noise_rng, particle_rng = rng.spawn(3)
        frames = capture_views(world, belief_camera(world, camera), views, view_rng, keep_current=True)
        obs = detect_links(frames, Predictor(model, frames[0].intrinsics, noise, device, refine), config,
                           noise_rng)
        meta = {"source": "detector", "object": {"name": world.desc.name, "folder": str(world.desc.folder)},
                "checkpoint": str(checkpoint)}
        return belief_from_observation(obs, config, particle_rng, meta)

    return build


def run(cfg) -> dict:
    """Build, save and draw the belief of the configured object; returns a summary (paths, sizes, seconds)."""
    from perception.belief.build import belief_from_observation
    from perception.belief.plot import draw_belief

    out_dir = Path(cfg.out_dir)
    write_config(cfg, out_dir, "belief_config.yaml")
    runner = BeliefRunner(cfg)
    start = time.perf_counter()
    world, frames, rngs = runner.world_and_views(int(cfg.object.seed))
    render_seconds = time.perf_counter() - start
    obs = runner.detect(frames, rngs[1])
    obs.seconds = {"world_and_views": render_seconds, **obs.seconds}
    meta = runner.meta(int(cfg.object.seed), str(world.desc.folder))
    belief = belief_from_observation(obs, runner.config, rngs[2], meta)
    seconds = obs.seconds | {"total": time.perf_counter() - start}
    belief = dataclasses.replace(belief, meta=belief.meta | {"seconds": seconds})
    path = belief.save(out_dir / "belief.npz")
    picture = None
    if cfg.draw:
        title = f"{world.desc.name}: {belief.num_particles} particles, {belief.num_links} candidate links"
        picture = draw_belief(belief, out_dir / "belief.png", obs.frames[0].rgb, title)
    types = np.bincount(belief.joint_type.ravel(), minlength=3)
    print(f"belief of {world.desc.name}: {belief.num_particles} particles x {belief.num_links} candidate links "
          f"over {len(belief.points)} points from {len(obs.frames)} views (detections per view "
          f"{obs.detections_per_view}); joint types prismatic/revolute/fixed {types.tolist()}; "
          f"{seconds['total']:.2f} s ({', '.join(f'{k} {v:.2f}' for k, v in seconds.items() if k != 'total')})")
    print(f"wrote {path}" + (f" and {picture}" if picture else ""))
    return {"belief": str(path), "picture": str(picture) if picture else None, "particles": belief.num_particles,
            "links": belief.num_links, "points": len(belief.points), "seconds": seconds,
            "meta": json.loads(json.dumps(meta))}


CONF_DIR = str(Path(__file__).resolve().parents[1] / "conf")


@hydra.main(config_path=CONF_DIR, config_name="belief", version_base="1.3")
def main(cfg) -> None:
    run(cfg)


if __name__ == "__main__":
    main()
