"""OPD metrics of a trained detector for several box-NMS IoU thresholds (``DetectorConfig.nms_iou``).

    python benchmarks/studies/detector_nms.py --checkpoint <run>/checkpoints/step_0004500.pt \
        [--dataset data/render/det_tune --nms 0.1,0.2,0.25,0.3,0.35,0.4,0.5,0.7]

Run it on a split that is never reported on (the default: object seeds from 400000, rendered with
``python -m pipeline.render object.seed=400000 seed=4 num_objects=30 configs=2 views=2 num_shards=2
out_dir=data/render/det_tune``): the threshold is then chosen without looking at the held-out splits.
Axes are refined on depth as in the eval stage. Prints one JSON line: PDet / M / MA / MAO per threshold.
"""
from __future__ import annotations

import argparse
import json

import torch

from perception.detector.checkpoint import load_detector
from perception.detector.dataset import ShardDataset
from perception.detector.evaluate import evaluate_detector


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--dataset", default="data/render/det_tune")
    ap.add_argument("--nms", default="0.1,0.2,0.25,0.3,0.35,0.4,0.5,0.7", help="comma-separated IoU thresholds")
    ap.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    model = load_detector(args.checkpoint)
    mc = model.config
    data = ShardDataset(args.dataset, mc.image_size, mc.in_channels, mc.depth_scale)
    out = {"checkpoint": args.checkpoint, "dataset": args.dataset, "frames": len(data), "nms_iou": {}}
    for iou in (float(x) for x in args.nms.split(",")):
        model.rcnn.roi_heads.nms_thresh = iou
        m = evaluate_detector(model, data, progress=False)
        out["nms_iou"][str(iou)] = {k: round(float(m[k]), 4) for k in ("PDet", "M", "MA", "MAO")}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
