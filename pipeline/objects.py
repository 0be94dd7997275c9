"""The configured objects (the ``object`` group: generated, or real folders at real-world size), and the
object seen by the detector: what the stages share.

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


def real_size_config(obj, key: str = "object") -> "RealSizeConfig":
    """The ``RealSizeConfig`` of an ``object`` group (a DictConfig or its container) mounted at ``key``."""
    from perception.assets.real_size import RealSizeConfig

    defaults = RealSizeConfig()
    try:
        return RealSizeConfig(obj.get("height"), obj.get("scale"), float(obj.get("mass", defaults.mass)),
                              bool(obj.get("on_floor", defaults.on_floor)))
    except ValueError as err:
        raise ConfigError(f"{key}: {err}") from None


def real_sources(obj, key: str = "object") -> list[Path]:
    """The original real folders of an ``object`` group: ``path`` (one folder) or every subfolder of ``root``
    holding a mobility.urdf (name order), only ``ids`` when given; ``ConfigError`` names the field (under
    ``key``, where the group is mounted: ``object``, or ``real`` for a stage's second, real set)."""
    path, root, ids = obj.get("path"), obj.get("root"), obj.get("ids")
    if bool(path) == bool(root):
        raise ConfigError(f"{key}.path={path}, {key}.root={root}: give exactly one (a PartNet-Mobility folder, "
                          "or a folder of them)")
    if path:
        if ids:
            raise ConfigError(f"{key}.ids={list(ids)}: only with {key}.root ({key}.path is one folder)")
        return [partnet_folder(path, f"{key}.path")]
    if not Path(root).is_dir():
        raise ConfigError(f"{key}.root={root}: no such folder (set STRUG_ASSETS or {key}.root)")
    if ids:
        return [partnet_folder(str(Path(root) / str(i)), f"{key}.ids ({i} under {key}.root={root})") for i in ids]
    found = sorted(p.resolve() for p in Path(root).iterdir() if (p / "mobility.urdf").is_file())
    if not found:
        raise ConfigError(f"{key}.root={root}: no subfolder holds a mobility.urdf")
    return found


def check_object_group(cfg, key: str = "object") -> None:
    """``cfg[key].source`` (the group mounted at ``key``) and, for real objects, the folders and size settings."""
    obj = cfg[key]
    if obj.source == "partnet_mobility":
        real_sources(obj, key)
        real_size_config(obj, key)
    elif obj.source != "generated":
        raise ConfigError(f"{key}.source={obj.source!r}: expected 'generated' or 'partnet_mobility'")


def real_folders(obj, objects_dir, key: str = "object") -> list[Path]:
    """The real-size copies (``perception.assets.real_size``) of the group's real folders, under ``objects_dir``."""
    from perception.assets.real_size import prepare_real_object

    size = real_size_config(obj, key)
    return [prepare_real_object(folder, objects_dir, size) for folder in real_sources(obj, key)]


def object_count(cfg) -> int:
    """How many objects a stage runs over: ``num_objects`` generated ones, or every real folder of the group."""
    if cfg.object.source == "partnet_mobility":
        return len(real_sources(cfg.object))
    return int(cfg.num_objects)


def dataset_objects(cfg) -> dict:
    """The object fields of a dataset job (``RenderJob``, ``InteractionJob``) of the ``object`` group, checked:
    a real set (its original folders, ``real_size``; ``num_objects`` its size, at most that many shards) or
    ``num_objects`` generated objects (``generator``)."""
    check_object_group(cfg)
    obj = OmegaConf.to_container(cfg.object, resolve=True)
    if obj["source"] == "partnet_mobility":
        folders = tuple(str(f) for f in real_sources(obj))
        return dict(num_objects=len(folders), num_shards=min(int(cfg.num_shards), len(folders)), generator=None,
                    folders=folders, real_size=real_size_config(obj))
    from perception.assets.layout import GeneratorConfig

    return dict(num_objects=cfg.num_objects, num_shards=cfg.num_shards,
                generator=dataclass_with_tuples(GeneratorConfig, obj["generator"]))


def check_observed_objects(cfg) -> tuple[Path, DetectorBeliefConfig]:
    """Check the settings of the observed objects before any work (``num_objects``, ``num_threads``, the
    object, ``detector.*`` and its checkpoint); returns (the checkpoint file, the detector belief config)."""
    check_at_least(cfg.num_objects, "num_objects", 1)
    check_at_least(cfg.num_threads, "num_threads", 1)
    check_object_group(cfg)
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


def object_folder(cfg, index: int) -> Path:
    """Object ``index``'s PartNet-Mobility folder: generated for seed ``object.seed + index`` under
    ``objects_dir``, or the real-size copy of the group's real folder ``index`` (cycling)."""
    from perception.assets.generator import generate_object
    from perception.assets.layout import GeneratorConfig
    from perception.assets.real_size import prepare_real_object

    check_object_group(cfg)
    obj = OmegaConf.to_container(cfg.object, resolve=True)
    if obj["source"] == "generated":
        return generate_object(dataclass_with_tuples(GeneratorConfig, obj["generator"]), int(obj["seed"]) + index,
                               cfg.objects_dir)
    sources = real_sources(obj)
    return prepare_real_object(sources[index % len(sources)], cfg.objects_dir, real_size_config(obj))


def observed_world(cfg, index: int):
    """(world, head camera) of object ``index`` of the group (``object_folder``)."""
    from perception.assets.loader import load_partnet_mobility
    from perception.world.camera import HeadCamera
    from perception.world.scene import CabinetWorld, SceneConfig

    desc = load_partnet_mobility(object_folder(cfg, index))
    scene = OmegaConf.to_container(cfg.scene, resolve=True) | {"density": cfg.object.density}
    world = CabinetWorld(desc, dataclass_with_tuples(SceneConfig, scene))
    return world, HeadCamera(world.scene, camera_config(cfg))


def object_rng(seed: int, object_seed: int) -> np.random.Generator:
    """The stream of one object's belief (``DetectorBelief`` spawns it into views, detector noise, particles),
    so object i of the coverage study is the belief stage's belief of ``object.seed + i``."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(object_seed)]))


def belief_meta(cfg, source, object_seed: int, world) -> dict:
    """The provenance a belief file carries: its object (``folder``: what the plan stage loads, a real
    object's real-size copy; a real one also its ``id`` and original ``real_folder``), the views' camera, the
    checkpoint, a config hash."""
    c = OmegaConf.to_container(cfg, resolve=True)
    obj = {"name": c["object"]["name"], "source": c["object"]["source"], "seed": int(object_seed),
           "folder": str(world.desc.folder)}
    real = world.desc.placement.source
    if real is not None:
        obj |= {"id": Path(real).name, "real_folder": str(real)}
    keyed = {k: c[k] for k in ("camera", "scene", "seed")} | {"object": c["object"] | {"seed": int(object_seed)}
                                                              | ({"id": obj["id"]} if real is not None else {})}
    keyed["detector"] = c["detector"] | {"checkpoint": str(source.checkpoint)}
    return {"source": "detector", "object": obj, "camera": c["camera"], "seed": int(c["seed"]),
            "config_hash": config_hash(keyed), "checkpoint": str(source.checkpoint), "checkpoint_step": source.step}
