"""End-to-end frames/s of the render stage against the raw SAPIEN render of the same camera, one run.

    python benchmarks/render_speed.py [--objects 2 --configs 4 --views 8 --sizes 128 256]

Prints one JSON line: per size, ``stage_fps`` (pipeline.render's ``run``: object generation and build,
joint sampling, render, masks, annotations, COCO RLE, shard writes, manifest), ``raw_fps`` (camera
``take_picture`` + colour/position/segmentation readback only, same object, camera and size) and their
``ratio``; the top-level ``stage_fps``/``raw_fps``/``ratio`` are those of the first size. The one-off
Vulkan pipeline compilation of a process is done before timing and reported as ``warmup_s``.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from hydra import compose, initialize_config_dir  # noqa: E402

from perception.assets.generator import generate_object  # noqa: E402
from perception.assets.layout import GeneratorConfig  # noqa: E402
from perception.assets.loader import load_partnet_mobility  # noqa: E402
from perception.world.camera import CameraConfig, HeadCamera  # noqa: E402
from perception.world.scene import CabinetWorld  # noqa: E402
from perception.world.views import sample_view  # noqa: E402
from pipeline.render import register_schemas, run  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def raw_fps(size: int, folder: Path, repeats: int = 40) -> float:
    world = CabinetWorld(load_partnet_mobility(folder))
    camera = HeadCamera(world.scene, CameraConfig(width=size, height=size))
    rng = np.random.default_rng(0)
    poses = [sample_view(world, camera.config, rng) for _ in range(repeats)]
    camera.set_pose(poses[0])
    camera.render_raw()
    times = []
    for pose in poses:  # a new pose per frame, as in the stage: a static camera renders faster
        camera.set_pose(pose)
        start = time.perf_counter()
        camera.render_raw()
        times.append(time.perf_counter() - start)
    return 1.0 / statistics.median(times)


def stage_fps(size: int, args, out_dir: Path) -> float:
    overrides = [f"num_objects={args.objects}", f"num_shards={args.objects}", f"configs={args.configs}",
                 f"views={args.views}", f"camera.width={size}", f"camera.height={size}", "object=mixed",
                 f"out_dir={out_dir}"]
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        cfg = compose(config_name="render", overrides=overrides)
    start = time.perf_counter()
    result = run(cfg)
    return result["frames"] / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", type=int, default=2)
    parser.add_argument("--configs", type=int, default=4)
    parser.add_argument("--views", type=int, default=8)
    parser.add_argument("--sizes", type=int, nargs="+", default=[128, 256])
    args = parser.parse_args()
    register_schemas()
    with tempfile.TemporaryDirectory() as tmp:
        folder = generate_object(GeneratorConfig(family="mixed"), 0, Path(tmp) / "objects")
        start = time.perf_counter()
        raw_fps(args.sizes[0], folder, repeats=1)
        warmup = time.perf_counter() - start
        results = {}
        for size in args.sizes:
            stage = stage_fps(size, args, Path(tmp) / f"stage_{size}")
            raw = raw_fps(size, folder)
            results[str(size)] = {"stage_fps": round(stage, 1), "raw_fps": round(raw, 1), "ratio": round(stage / raw, 3)}
    first = results[str(args.sizes[0])]
    print(json.dumps({**first, "by_size": results, "warmup_s": round(warmup, 2),
                      "frames_per_size": args.objects * args.configs * args.views}))


if __name__ == "__main__":
    main()
