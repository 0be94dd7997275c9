"""Seconds per detector training step (forward + backward + AdamW) for model variants.

    python benchmarks/detector_step.py [--dataset data/render/det_heldout --steps 12 --batch-size 4 --threads 1]

Variants, each from the same seed on the same batches of ``--dataset`` (a render-stage dataset at 128 px):
``reference`` is the previous default (FPN and mask head 128 channels, no GroupNorm in them, no
segmentation head); ``default`` is ``DetectorConfig()``; ``default_no_aux`` drops the segmentation and
boundary heads (their cost); ``default_unfused`` steps the default model with the per-parameter AdamW the
training used before (``fused=False``); ``sampling_2`` is the default with torchvision's RoIAlign sampling
ratio of 2 (the default before 1), ``pre_nms_500`` keeps 500 instead of 1,000 anchors per level before the
RPN's NMS in training. ``--variants`` picks some. The first 2 steps of each are not timed (allocator
warm-up). Prints one JSON line: per variant the median and mean seconds per step and the ratio of the
reference's median to it.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import time

import torch

from perception.detector.config import DetectorConfig, TrainConfig
from perception.detector.dataset import ShardDataset, collate
from perception.detector.model import PartDetector
from perception.detector.train import batch_samples, loss_weight

VARIANTS = {
    "reference": dict(fpn_channels=128, mask_head_channels=128, head_norm=False, semantic_head=False,
                      boundary_head=False, roi_sampling_ratio=2),
    "default": {},
    "default_no_aux": dict(semantic_head=False, boundary_head=False),
    "default_unfused": {},
    "sampling_2": dict(roi_sampling_ratio=2),
    "pre_nms_500": dict(rpn_pre_nms_train=500),
}
UNFUSED = {"reference", "default_unfused"}
"""Variants stepped with the per-parameter AdamW (the reference is the old model with the old optimizer)."""


def step_seconds(config: DetectorConfig, data: ShardDataset, cfg: TrainConfig, steps: int,
                 fused: bool = True) -> list[float]:
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        model = PartDetector(config).train()
        optimizer = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, fused=fused)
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
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    parser.add_argument("--rounds", type=int, default=2,
                        help="passes over the variants, interleaved (this host's speed drifts by ~10%% within minutes)")
    parser.add_argument("--variants", nargs="+", choices=sorted(VARIANTS), default=list(VARIANTS),
                        help="variants to time (the reference is always timed: the ratios are against it)")
    args = parser.parse_args()
    names = ["reference"] + [n for n in args.variants if n != "reference"]
    torch.set_num_threads(args.threads)
    cfg = dataclasses.replace(TrainConfig(), batch_size=args.batch_size)
    base = DetectorConfig()
    data = ShardDataset(args.dataset, base.image_size, base.in_channels, base.depth_scale, cfg.min_pixels)
    out = {"dataset": args.dataset, "steps": args.steps, "batch_size": args.batch_size, "threads": args.threads,
           "rounds": args.rounds, "variants": {}}
    times: dict[str, list[float]] = {name: [] for name in names}
    for _ in range(args.rounds):
        for name in names:
            fields = VARIANTS[name]
            times[name] += step_seconds(dataclasses.replace(base, **fields), data, cfg, args.steps, name not in UNFUSED)
    for name in names:
        out["variants"][name] = {"median_s": statistics.median(times[name]), "mean_s": statistics.mean(times[name]),
                                 "config": VARIANTS[name], "fused_adamw": name not in UNFUSED}
    ref = out["variants"]["reference"]["median_s"]
    for v in out["variants"].values():
        v["speedup_vs_reference"] = ref / v["median_s"]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
