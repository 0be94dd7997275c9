"""Collect Where2Act-style pull interactions (sharded, resumable, progress bar, interactions/s).

    python -m pipeline.collect_interactions                                  # training objects (seed 0..)
    python -m pipeline.collect_interactions object.seed=100000 num_objects=30 configs=2 num_shards=2  # held-out
    python -m pipeline.collect_interactions shard=1                          # one shard of the job
    python -m pipeline.collect_interactions object=real_train configs=2 num_shards=2   # a real set
    python -m pipeline.collect_interactions object=partnet_mobility object.path=<folder> configs=2

Real objects (the ``object`` group's ``path``, or ``root`` [+ ``ids``]) are pulled at real size (their copies
under ``out_dir/objects/real``); ``num_objects`` is the set's size there, at most that many shards.
"""
import dataclasses
import time
from pathlib import Path
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf
from tqdm import tqdm

import pipeline  # noqa: F401
from pipeline.files import write_config
from pipeline.schemas import CameraSchema, ObjectSchema, SceneSchema, dataclass_with_tuples, schema_of
from pipeline.objects import dataset_objects
from pipeline.validate import shards_to_run
from pipeline.hydra_setup import stage_main
from perception.affordance.collect import InteractionJob, collect_shard, interactions_of
from perception.affordance.interactions import PullConfig
from perception.dataset.shards import is_complete, remove_stale, update_manifest
from perception.world.camera import CameraConfig
from perception.world.scene import SceneConfig

_JOB = InteractionJob()
PullSchema = schema_of(PullConfig, "PullSchema", __name__)


@dataclasses.dataclass
class CollectSchema:
    paths: Any = MISSING
    object: ObjectSchema = MISSING  # the render stage's object group (generated, or real at real size)
    camera: CameraSchema = MISSING
    scene: SceneSchema = dataclasses.field(default_factory=SceneSchema)
    pull: PullSchema = dataclasses.field(default_factory=PullSchema)
    seed: int = _JOB.seed
    num_objects: int = _JOB.num_objects
    configs: int = _JOB.configs
    pixels: int = _JOB.pixels
    open_probability: float = _JOB.open_probability
    num_shards: int = _JOB.num_shards
    shard: Optional[int] = None
    out_dir: str = MISSING
    progress: bool = True
    """The progress bar (false for logs and tests)."""


ConfigStore.instance().store(name="collect_interactions_schema", node=CollectSchema)


def job_from_cfg(cfg) -> InteractionJob:
    """Plain ``InteractionJob`` from the composed config (``ConfigError`` for a bad ``object`` group)."""
    objects = dataset_objects(cfg)
    c = OmegaConf.to_container(cfg, resolve=True)
    obj = c["object"]
    return InteractionJob(
        configs=c["configs"], pixels=c["pixels"], open_probability=c["open_probability"], seed=c["seed"],
        object_seed=obj["seed"], scene=dataclass_with_tuples(SceneConfig, c["scene"] | {"density": obj["density"]}),
        camera=dataclass_with_tuples(CameraConfig, c["camera"]), pull=dataclass_with_tuples(PullConfig, c["pull"]),
        **objects)


def run(cfg) -> dict:
    """Collect the shards that are not complete yet, then rewrite ``manifest.json``."""
    job = job_from_cfg(cfg)
    out_dir = Path(cfg.out_dir)
    shards = shards_to_run(cfg.shard, job.num_shards)
    update_manifest(out_dir, job.as_dict(), job.num_shards)
    write_config(cfg, out_dir, "collect_config.yaml")
    todo = [s for s in shards if not is_complete(out_dir, s)]
    bound = sum(len(job.shard_objects(s)) for s in todo) * interactions_of(job) // max(job.num_objects, 1)
    start, count = time.perf_counter(), [0]

    with tqdm(total=bound, desc=f"collect {out_dir.name}", unit="pull", disable=not cfg.progress) as bar:
        def tick() -> None:
            count[0] += 1
            bar.update()
        for s in todo:
            remove_stale(out_dir, s)
            collect_shard(job, s, out_dir, on_interaction=tick)
    seconds = time.perf_counter() - start
    manifest = update_manifest(out_dir, job.as_dict(), job.num_shards)
    rate = count[0] / seconds if seconds > 0 else 0.0
    print(f"{count[0]} interactions in {seconds:.1f} s: {rate:.1f} interactions/s (shards {todo}, skipped "
          f"{[s for s in shards if s not in todo]}); manifest {out_dir / 'manifest.json'}")
    return {"interactions": count[0], "seconds": seconds, "rate": rate, "manifest": manifest, "collected": todo}


main = stage_main("collect_interactions", run)


if __name__ == "__main__":
    main()
