"""Render stage: a sharded, resumable dataset of RGB, depth, link masks and joint annotations (+ COCO JSON).

    python -m pipeline.render                                   # generated objects (object=mixed)
    python -m pipeline.render -m shard=0,1 num_shards=2         # shards in parallel (joblib launcher)
    python -m pipeline.render object=real_train configs=2 views=2     # a real set (conf/object/real_*.yaml)
    python -m pipeline.render object=partnet_mobility object.root=<folder> object.ids=[24644,7128]
    python -m pipeline.render object=partnet_mobility object.path=<folder> views=8 out_dir=<dir>

Real objects (one folder or a set) render through their real-size copies (``perception.assets.real_size``,
on the floor), written under ``out_dir/objects/real`` beside the generated ones; object i is the group's
folder i, ``num_objects`` is the set's size and a set of n objects has at most n shards.
"""
# No ``from __future__ import annotations`` here: the schemas are pickled into joblib workers, where
# string annotations could not be resolved.
import dataclasses
import logging
import time
from pathlib import Path
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf
from tqdm import tqdm

import pipeline  # noqa: F401  (registers ${repo_root:})
from pipeline.files import write_config
from pipeline.schemas import CameraSchema, ObjectSchema, SceneSchema, dataclass_with_tuples
from pipeline.objects import dataset_objects
from pipeline.validate import shards_to_run
from pipeline.hydra_setup import stage_main
from perception.dataset.render_job import RenderJob, render_shard
from perception.dataset.laps import Laps
from perception.dataset.prefetch import ObjectPrefetch
from perception.dataset.shards import ShardWriter, is_complete, remove_stale, update_manifest
from perception.world.camera import CameraConfig
from perception.world.scene import SceneConfig

log = logging.getLogger(__name__)


_JOB = RenderJob()  # the job defaults live in the library dataclass only


@dataclasses.dataclass
class RenderSchema:
    paths: Any = MISSING
    object: ObjectSchema = MISSING
    camera: CameraSchema = MISSING
    scene: SceneSchema = dataclasses.field(default_factory=SceneSchema)
    seed: int = _JOB.seed
    num_objects: int = _JOB.num_objects
    configs: int = _JOB.configs
    views: int = _JOB.views
    open_probability: float = _JOB.open_probability
    num_shards: int = _JOB.num_shards
    lighting: str = _JOB.lighting
    """fixed (the scene's default lights) or random (per-object jittered lights, for training sets)."""
    shard: Optional[int] = None
    out_dir: str = MISSING
    progress: bool = True
    """The progress bar (false for logs and tests)."""


def register_schemas() -> None:
    """Register the render schema (typos in overrides fail) (``${basename:}`` comes from pipeline.hydra_setup)."""
    ConfigStore.instance().store(name="render_schema", node=RenderSchema)


register_schemas()


def job_from_cfg(cfg) -> RenderJob:
    """Plain ``RenderJob`` from the composed config (``ConfigError`` for a bad ``object`` group)."""
    objects = dataset_objects(cfg)
    c = OmegaConf.to_container(cfg, resolve=True)
    obj = c["object"]
    scene = c["scene"] | {"density": obj["density"]}
    return RenderJob(
        configs=c["configs"], views=c["views"], open_probability=c["open_probability"], seed=c["seed"],
        lighting=c["lighting"],
        object_seed=obj["seed"], scene=dataclass_with_tuples(SceneConfig, scene),
        camera=dataclass_with_tuples(CameraConfig, c["camera"]), **objects,
    )


def run(cfg) -> dict:
    """Render the shards of this run that are not complete yet, then rewrite ``manifest.json``.

    Object i + 1 is generated and loaded on a thread while object i renders, and shard s is written on
    another while shard s + 1 renders (atomically, as before; the manifest is rewritten once all are).
    The result's ``phases_s`` holds the main thread's seconds per phase (generate: waiting for the
    object; build: world and camera; poses; submit; render: waiting for the picture; frame: RGB, depth,
    mask; annotate; progress; coco; write: waiting for the writer) and ``write_background``, the writer
    thread's seconds (overlapping the rendering)."""
    job = job_from_cfg(cfg)
    out_dir = Path(cfg.out_dir)
    shards = shards_to_run(cfg.shard, job.num_shards)
    update_manifest(out_dir, job.as_dict(), job.num_shards)  # fails early on a config mismatch
    write_config(cfg, out_dir, "render_config.yaml")
    todo = [s for s in shards if not is_complete(out_dir, s)]
    skipped = [s for s in shards if s not in todo]
    frames = sum(len(job.shard_objects(s)) for s in todo) * job.configs * job.views
    laps = Laps()
    start = time.perf_counter()
    order = [i for s in todo for i in job.shard_objects(s)]
    with (tqdm(total=frames, desc=f"render {out_dir.name}", unit="frame", disable=not cfg.progress) as bar,
          ShardWriter() as writer, ObjectPrefetch(job, order, out_dir / "objects") as objects):
        for s in todo:
            remove_stale(out_dir, s)
            render_shard(job, s, out_dir, on_frame=bar.update, writer=writer, laps=laps, objects=objects)
        laps.restart()
    laps.lap("write")  # waiting for the last shard
    seconds = time.perf_counter() - start
    phases = laps.seconds | {"write_background": writer.seconds}
    manifest = update_manifest(out_dir, job.as_dict(), job.num_shards)
    fps = frames / seconds if frames else 0.0
    print(f"rendered {frames} frames in {seconds:.2f} s: {fps:.1f} frames/s "
          f"(shards rendered {todo}, skipped {skipped}); manifest {out_dir / 'manifest.json'}")
    return {"out_dir": str(out_dir), "rendered": todo, "skipped": skipped, "frames": frames, "seconds": seconds,
            "fps": fps, "manifest": manifest, "phases_s": phases}


main = stage_main("render", run)


if __name__ == "__main__":
    # Run the imported ``pipeline.render`` rather than this ``__main__`` copy, so that the schemas the
    # joblib launcher pickles belong to a module the workers can import.
    from pipeline.render import main as imported_main

    imported_main()
