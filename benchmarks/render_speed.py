"""End-to-end frames/s of the render stage against the raw SAPIEN render of the same frames, one process.

    python benchmarks/render_speed.py [--objects 8 --configs 4 --views 8 --repeats 3 --sizes 128 256]

Per size and repeat: ``stage`` is pipeline.render's ``run`` (object generation and build, joint sampling,
camera poses, render, masks, annotations, COCO RLE, shard writes, manifest) into a fresh folder, timed
around the call; ``raw`` then renders the same frames (the same objects, joint values and camera poses,
replayed from the same seeds and checked against the shards' extrinsics) with camera ``take_picture`` +
colour/position/segmentation readback only, timing just that (the worlds are built untimed). Repeats
alternate stage and raw, so a change of machine load hits both.

Prints one JSON line; per size: ``stage_fps``, ``raw_fps`` and ``ratio`` from the medians over repeats,
the per-repeat seconds, ``phases_ms_per_frame`` (the stage's main thread, median per phase;
``write_background`` is the writer thread, overlapping the rendering) and ``ratio_median_frame``, the
stricter ratio against the median single-frame raw time (the earlier definition, under which raw's slow
frames, the first of each camera and those another process delays, count against the stage only). The
top-level ``stage_fps``/``raw_fps``/``ratio`` are those of the first size. The one-off Vulkan pipeline
compilation of a process is done before timing (``warmup_s``).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir

from perception.assets.loader import load_partnet_mobility
from perception.dataset.render_job import object_plans
from perception.world.camera import HeadCamera
from perception.world.scene import CabinetWorld
from pipeline.render import job_from_cfg, register_schemas, run

REPO = Path(__file__).resolve().parents[1]


def stage_cfg(size: int, args, out_dir: Path):
    overrides = [f"num_objects={args.objects}", f"num_shards={args.objects}", f"configs={args.configs}",
                 f"views={args.views}", f"camera.width={size}", f"camera.height={size}", "object=mixed",
                 f"out_dir={out_dir}"]
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        return compose(config_name="render", overrides=overrides)


def stage_seconds(cfg) -> tuple[float, dict]:
    """Seconds of one ``run`` and its ``phases_s``."""
    start = time.perf_counter()
    result = run(cfg)
    return time.perf_counter() - start, result["phases_s"]


def raw_seconds(cfg) -> list[float]:
    """Seconds of ``render_raw`` of each frame the stage rendered into ``cfg.out_dir``."""
    job, out_dir = job_from_cfg(cfg), Path(cfg.out_dir)
    streams = np.random.SeedSequence(job.seed).spawn(job.num_objects)
    per_object = job.configs * job.views
    times = []
    for i in range(job.num_objects):
        shard = np.load(out_dir / "shards" / f"shard_{i % job.num_shards:05d}" / "frames.npz")
        rows = np.flatnonzero(shard["image_id"] // per_object == i)
        world = CabinetWorld(load_partnet_mobility(job.object_folder(i, out_dir / "objects")), job.scene)
        camera = HeadCamera(world.scene, job.camera)
        plans = object_plans(world, job.camera, job, np.random.default_rng(streams[i]))
        for plan, row in zip(plans, rows, strict=True):
            camera.set_pose(plan.pose)
            if not np.array_equal(camera.extrinsics(), shard["extrinsics"][row]):
                raise RuntimeError(f"object {i}: the replayed camera pose differs from the stage's")
            start = time.perf_counter()
            camera.render_raw()
            times.append(time.perf_counter() - start)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, default=8)
    parser.add_argument("--configs", type=int, default=4)
    parser.add_argument("--views", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--sizes", type=int, nargs="+", default=[128, 256])
    args = parser.parse_args()
    register_schemas()
    frames = args.objects * args.configs * args.views
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()  # one frame: the process's Vulkan pipelines compile here
        stage_seconds(stage_cfg(args.sizes[0], argparse.Namespace(objects=1, configs=1, views=1), Path(tmp) / "warm"))
        warmup = time.perf_counter() - start
        results = {}
        for size in args.sizes:
            stage, raw, phases, frame_medians = [], [], [], []
            for r in range(args.repeats):
                cfg = stage_cfg(size, args, Path(tmp) / f"stage_{size}_{r}")
                seconds, phase = stage_seconds(cfg)
                stage.append(seconds)
                phases.append(phase)
                times = raw_seconds(cfg)
                raw.append(sum(times))
                frame_medians.append(statistics.median(times))
                shutil.rmtree(cfg.out_dir)
            s, w = statistics.median(stage), statistics.median(raw)
            ms = {k: round(1e3 * statistics.median(p.get(k, 0.0) for p in phases) / frames, 3) for k in phases[0]}
            results[str(size)] = {"stage_fps": round(frames / s, 1), "raw_fps": round(frames / w, 1),
                                  "ratio": round(w / s, 3), "stage_s": [round(x, 3) for x in stage],
                                  "raw_s": [round(x, 3) for x in raw], "phases_ms_per_frame": ms,
                                  "raw_ms_per_frame": round(1e3 * w / frames, 3),
                                  "ratio_median_frame": round(frames * statistics.median(frame_medians) / s, 3)}
    first = {k: results[str(args.sizes[0])][k] for k in ("stage_fps", "raw_fps", "ratio")}
    print(json.dumps({**first, "by_size": results, "warmup_s": round(warmup, 2), "frames_per_size": frames,
                      "repeats": args.repeats, "loadavg_before": [round(x, 2) for x in load_before],
                      "loadavg_after": [round(x, 2) for x in os.getloadavg()]}))


if __name__ == "__main__":
    main()
