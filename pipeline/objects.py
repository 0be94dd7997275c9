"""The configured object seen by the detector: what the belief stage and the coverage study share.

``cfg`` is a composed ``BeliefStageSchema`` (or one extending it): the ``object`` group, ``scene``,
``camera``, ``detector``, ``seed``, ``objects_dir``, ``device``, ``num_threads``.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from pipeline.files import config_hash, resolve_checkpoint
from pipeline.schemas import dataclass_with_tuples, detector_belief_config
from pipeline.validate import ConfigError, check_at_least, partnet_folder
from perception.belief.detector_source import DetectorBeliefConfig
from perception.world.camera import CameraConfig


def camera_config(cfg) -> CameraConfig:
    return dataclass_with_tuples(CameraConfig, OmegaConf.to_container(cfg.camera, resolve=True))


def check_observed_objects(cfg) -> tuple[Path, DetectorBeliefConfig]:
    """Check the settings of the observed objects before any work (``num_objects``, ``num_threads``, the
    object, ``detector.*`` and its checkpoint); returns (the checkpoint file, the detector belief config)."""
    check_at_least(cfg.num_objects, "num_objects", 1)
    check_at_least(cfg.num_threads, "num_threads", 1)
    if cfg.object.source == "partnet_mobility":
        partnet_folder(cfg.object.path)
    elif cfg.object.source != "generated":
        raise ConfigError(f"object.source={cfg.object.source!r}: expected 'generated' or 'partnet_mobility'")
    config = detector_belief_config(cfg.detector)
    camera_config(cfg)
    if not cfg.detector.checkpoint:
        raise ConfigError("detector.checkpoint=None: give a detector step_XXXXXXX.pt or a training run dir")
    return resolve_checkpoint(cfg.detector.checkpoint, "detector", "detector.checkpoint"), config


def detector_source(cfg, checkpoint: Path, config: DetectorBeliefConfig):
    """The ``DetectorBelief`` of ``check_observed_objects``'s checkpoint and config, its camera checked
    against ``camera.*`` (``BeliefError``)."""
    import torch

    from perception.belief.detector_source import DetectorBelief

    torch.set_num_threads(int(cfg.num_threads))
    source = DetectorBelief(checkpoint, config, cfg.device)
    source.check_camera(camera_config(cfg))
    return source


def object_folder(cfg, object_seed: int) -> Path:
    """The object's PartNet-Mobility folder: generated for ``object_seed`` under ``objects_dir``, or the given one."""
    from perception.assets.generator import generate_object
    from perception.assets.layout import GeneratorConfig

    obj = OmegaConf.to_container(cfg.object, resolve=True)
    if obj["source"] == "generated":
        return generate_object(dataclass_with_tuples(GeneratorConfig, obj["generator"]), object_seed, cfg.objects_dir)
    if obj["source"] != "partnet_mobility":
        raise ConfigError(f"object.source={obj['source']!r}: expected 'generated' or 'partnet_mobility'")
    return partnet_folder(obj["path"])


def observed_world(cfg, object_seed: int):
    """(world, head camera) of the object of ``object_seed`` (or the configured real folder)."""
    from perception.assets.loader import load_partnet_mobility
    from perception.world.camera import HeadCamera
    from perception.world.scene import CabinetWorld, SceneConfig

    desc = load_partnet_mobility(object_folder(cfg, object_seed))
    scene = OmegaConf.to_container(cfg.scene, resolve=True) | {"density": cfg.object.density}
    world = CabinetWorld(desc, dataclass_with_tuples(SceneConfig, scene))
    return world, HeadCamera(world.scene, camera_config(cfg))


def object_rng(seed: int, object_seed: int) -> np.random.Generator:
    """The stream of one object's belief (``DetectorBelief`` spawns it into views, detector noise, particles),
    so object i of the coverage study is the belief stage's belief of ``object.seed + i``."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(object_seed)]))


def belief_meta(cfg, source, object_seed: int, world) -> dict:
    """The provenance a belief file carries: its object, the views' camera, the checkpoint, a config hash."""
    c = OmegaConf.to_container(cfg, resolve=True)
    keyed = {k: c[k] for k in ("camera", "scene", "seed")} | {"object": c["object"] | {"seed": int(object_seed)}}
    keyed["detector"] = c["detector"] | {"checkpoint": str(source.checkpoint)}
    obj = {"name": c["object"]["name"], "source": c["object"]["source"], "seed": int(object_seed),
           "folder": str(world.desc.folder)}
    return {"source": "detector", "object": obj, "camera": c["camera"], "seed": int(c["seed"]),
            "config_hash": config_hash(keyed), "checkpoint": str(source.checkpoint), "checkpoint_step": source.step}
