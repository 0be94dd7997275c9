"""Where a detector loses parts: per ground-truth part, the best-overlapping detection's IoU and category.

    python benchmarks/studies/detector_part_misses.py --checkpoint <run>/checkpoints/step_0004500.pt \
        [--datasets 'data/render/det_real/*_128px_fov40'] [--min-score 0.3]

``--datasets`` is a glob of render-stage folders (eval_detector caches the real objects' renders under
``data/render/det_real``). A part is *found* when a detection (score >= ``--min-score``) overlaps its mask at
IoU >= 0.5, *typed right* when that detection's category is the part's. Prints one JSON line: per
dataset and category, parts / found / typed right / median area (pixels), and per area bin the same.
"""
from __future__ import annotations

import argparse
import glob
import json
from pathlib import Path

import numpy as np
import torch

from perception.detector.checkpoint import load_detector
from perception.detector.dataset import ShardDataset
from perception.detector.evaluate import collect

CATEGORY = {1: "drawer", 2: "door", 3: "lid"}
"""Ground-truth ``labels`` (category + 1) by name."""
AREA_BINS = (16, 64, 150, 400, 10 ** 9)
"""Part-area bin edges, pixels (128 px images: a drawer front 3 x 20 px is 60)."""


def part_rows(gts: list[dict], preds: list[dict], min_score: float) -> list[tuple[int, int, float, int]]:
    """(category + 1, area px, best IoU, that detection's category + 1 or -1) of every ground-truth part."""
    rows = []
    for gt, pr in zip(gts, preds):
        keep = np.asarray(pr["scores"]) >= min_score
        masks, labels = np.asarray(pr["masks"])[keep], np.asarray(pr["labels"])[keep]
        for mask, label in zip(gt["masks"], gt["labels"]):
            inter = (masks & mask[None]).sum(axis=(1, 2))
            union = (masks | mask[None]).sum(axis=(1, 2))
            iou = np.divide(inter, union, out=np.zeros(len(masks)), where=union > 0)
            best = int(iou.argmax()) if len(iou) else -1
            rows.append((int(label), int(mask.sum()), float(iou[best]) if best >= 0 else 0.0,
                         int(labels[best]) if best >= 0 else -1))
    return rows


def summary(rows: list[tuple[int, int, float, int]]) -> dict:
    """Counts per category and per area bin (``part_rows`` rows)."""
    out = {}
    for cat, name in CATEGORY.items():
        sel = [r for r in rows if r[0] == cat]
        if not sel:
            continue
        found = [r for r in sel if r[2] >= 0.5]
        entry = {"parts": len(sel), "found": len(found), "typed_right": sum(r[3] == cat for r in found),
                 "median_area": float(np.median([r[1] for r in sel]))}
        for lo, hi in zip(AREA_BINS[:-1], AREA_BINS[1:]):
            b = [r for r in sel if lo <= r[1] < hi]
            fb = [r for r in b if r[2] >= 0.5]
            entry[f"area_{lo}_{hi if hi < 10 ** 9 else 'up'}"] = [len(b), len(fb), sum(r[3] == cat for r in fb)]
        out[name] = entry
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--datasets", default="data/render/det_real/*_128px_fov40")
    ap.add_argument("--min-score", type=float, default=0.3)
    ap.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    model = load_detector(args.checkpoint)
    mc = model.config
    paths = sorted(glob.glob(args.datasets))
    if not paths:
        raise SystemExit(f"--datasets {args.datasets!r} matches no folder (run eval_detector on the real set first)")
    result, pooled = {"checkpoint": args.checkpoint, "min_score": args.min_score, "datasets": {}}, []
    for path in paths:
        data = ShardDataset(path, mc.image_size, mc.in_channels, mc.depth_scale, 16)
        rows = part_rows(*collect(model, data, progress=False), args.min_score)
        result["datasets"][Path(path).name] = summary(rows)
        pooled += rows
    result["pooled"] = summary(pooled)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
