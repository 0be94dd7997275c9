"""The handle's say on a door's hinge side (``RefineConfig.handle_*``): on ground-truth masks and on a detector's.

    python benchmarks/studies/detector_handle_hinge.py [--checkpoint <run>/checkpoints/step_0004500.pt] \
        [--datasets data/render/det_tune]

``gt_masks``: for every visible revolute part of the splits, the refinement's frame is built from its
ground-truth mask, depth and colours; ``fired`` counts the parts where a handle decides the hinge edge
(per cue: depth only, depth and colour), ``right`` those where that edge is the true axis (within 10 deg).
With ``--checkpoint``: OPD metrics of the detector pooled over the splits, the detections refined without
the handle, with the depth cue only and with both (the model runs once; only the refinement differs).
Prints one JSON line.
"""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import torch

from detector_common import load_splits, parser
from perception.detector.checkpoint import load_detector
from perception.detector.config import DetectorConfig
from perception.detector.dataset import ShardDataset, back_project
from perception.detector.evaluate import collect
from perception.detector.metrics import axis_angle_deg, opd_metrics
from perception.detector.refine import REVOLUTE, RefineConfig, part_frame, refine_detections, refine_joint

VARIANTS = {"no_handle": dict(handle_hinge=False), "depth": {}, "depth_color": dict(handle_color=0.2)}
"""Refinements compared: without the handle rule, the default (the depth cue), depth and colour cues."""


def frame_inputs(data: ShardDataset, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Depth (H, W) metres, intrinsics (3, 3) and RGB (H, W, 3) in [0, 1] of frame ``i``."""
    return data.depth[i], np.asarray(data.frames[i]["intrinsics"]), data.rgb[i] / 255.0


def gt_mask_counts(data: ShardDataset, cfg: RefineConfig) -> dict:
    out = {"doors": 0, "fired": 0, "right": 0}
    for i, frame in enumerate(data.frames):
        depth, k, rgb = frame_inputs(data, i)
        for ann in frame["links"]:
            rows, cols = np.nonzero(data.mask[i] == ann["link_index"])
            if ann["joint_type"] not in ("revolute", "continuous") or len(rows) < data.min_pixels:
                continue
            f = part_frame(back_project(depth, rows, cols, k), cfg, np.random.default_rng([cfg.seed, 0]), rgb[rows, cols])
            if f is None:
                continue
            out["doors"] += 1
            if f.handle is None or np.abs(f.handle).max() < cfg.handle_off_centre:
                continue
            axis, _ = refine_joint(REVOLUTE, f.edges[0], f.center, f, cfg)  # the handle overrules this guess
            out["fired"] += 1
            out["right"] += int(axis_angle_deg(axis, np.asarray(ann["axis_camera"])) < 10.0)
    return out


def _refined(det: dict, data: ShardDataset, i: int, cfg: RefineConfig) -> dict:
    depth, k, rgb = frame_inputs(data, i)
    return refine_detections(det, depth, k, cfg, rgb)


def detector_metrics(model, splits: list[ShardDataset]) -> dict:
    raw = [collect(model, data, progress=False, refine=RefineConfig(enabled=False)) for data in splits]
    gts = [g for split_gts, _ in raw for g in split_gts]
    out = {}
    for name, fields in VARIANTS.items():
        cfg = dataclasses.replace(RefineConfig(), **fields)
        preds = [_refined(p, data, i, cfg) for data, (_, split_preds) in zip(splits, raw) for i, p in enumerate(split_preds)]
        m = opd_metrics(gts, preds)
        out[name] = {k: round(float(m[k]), 4) for k in ("PDet", "M", "MA", "MAO")}
    return out


def main() -> None:
    args = parser(__doc__.splitlines()[0], datasets="data/render/det_tune", checkpoint_required=False).parse_args()
    torch.set_num_threads(args.threads)
    model = load_detector(args.checkpoint) if args.checkpoint else None
    splits = load_splits(args.datasets, model.config if model is not None else DetectorConfig())
    out: dict = {"checkpoint": args.checkpoint, "datasets": args.datasets, "gt_masks": {}}
    for name, fields in VARIANTS.items():
        if name != "no_handle":
            counts = [gt_mask_counts(data, dataclasses.replace(RefineConfig(), **fields)) for data in splits]
            out["gt_masks"][name] = {k: sum(c[k] for c in counts) for k in counts[0]}
    if model is not None:
        out["detector"] = detector_metrics(model, splits)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
