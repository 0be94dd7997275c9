"""Seconds per detector training step (forward + backward + AdamW) for model variants, one CPU thread.

    python benchmarks/detector_step.py [--dataset data/render/det_heldout --steps 12 --batch-size 4]

Variants, each from the same seed on the same batches of ``--dataset`` (a render-stage dataset at 128 px):
``reference`` is the previous default (FPN and mask head 128 channels, no GroupNorm in them, no
segmentation head); ``default`` is ``DetectorConfig()``; ``default_no_aux`` drops the segmentation and
boundary heads (their cost). The first 2 steps of each are not timed (allocator warm-up). Prints one JSON
line: per variant the median and mean seconds per step and the ratio of the reference's median to it.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from perception.detector.config import DetectorConfig, TrainConfig  # noqa: E402
from perception.detector.dataset import ShardDataset, collate  # noqa: E402
from perception.detector.model import PartDetector  # noqa: E402
from perception.detector.train import batch_samples, loss_weight  # noqa: E402

VARIANTS = {
    "reference": dict(fpn_channels=128, mask_head_channels=128, head_norm=False, semantic_head=False,
                      boundary_head=False),
    "default": {},
    "default_no_aux": dict(semantic_head=False, boundary_head=False),
}


def step_seconds(config: DetectorConfig, data: ShardDataset, cfg: TrainConfig, steps: int) -> list[float]:
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        model = PartDetector(config).train()
        optimizer = torch.optim.AdamW(model.parameters(), lr=cfg.lr)
        times = []
        for step in range(steps + 2):
            images, targets = collate(batch_samples(data, cfg, step))
            start = time.perf_counter()
            parts = model(images, targets)
            loss = sum(v * loss_weight(k, cfg) for k, v in parts.items())
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            if step >= 2:
                times.append(time.perf_counter() - start)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", default="data/render/det_heldout")
    parser.add_argument("--steps", type=int, default=12)
    parser.add_argument("--batch-size", type=int, default=4)
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = dataclasses.replace(TrainConfig(), batch_size=args.batch_size)
    base = DetectorConfig()
    data = ShardDataset(args.dataset, base.image_size, base.in_channels, base.depth_scale, cfg.min_pixels)
    out = {"dataset": args.dataset, "steps": args.steps, "batch_size": args.batch_size, "threads": 1, "variants": {}}
    for name, fields in VARIANTS.items():
        times = step_seconds(dataclasses.replace(base, **fields), data, cfg, args.steps)
        out["variants"][name] = {"median_s": statistics.median(times), "mean_s": statistics.mean(times),
                                 "config": fields}
    ref = out["variants"]["reference"]["median_s"]
    for v in out["variants"].values():
        v["speedup_vs_reference"] = ref / v["median_s"]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
