"""OPD metrics of a trained detector with and without the category's type prior (``model.type_prior``).

    python benchmarks/studies/detector_type_prior.py --checkpoint <run>/checkpoints/step_0004500.pt \
        [--train-dataset data/render/det_train --datasets data/render/det_heldout,data/render/det_val,data/render/det_test]

For a checkpoint trained before ``PartDetector.type_counts`` existed: the counts are taken from its training
set (what training now stores in the checkpoint) and the held-out splits are scored pooled, as the eval stage
pools a list, once with the motion head's types alone and once with the prior. Axes are refined on depth.
Prints one JSON line.
"""
from __future__ import annotations

import json

from detector_common import model_and_data, parser
from perception.detector.dataset import ShardDataset
from perception.detector.evaluate import collect_splits, pooled
from perception.detector.metrics import opd_metrics


def pooled_metrics(model, splits: list[ShardDataset]) -> dict:
    m = opd_metrics(*pooled(collect_splits(model, splits, progress=False)))
    return {k: round(float(m[k]), 4) for k in ("PDet", "M", "MA", "MAO", "type_accuracy")}


def main() -> None:
    ap = parser(__doc__.splitlines()[0])
    ap.add_argument("--train-dataset", default="data/render/det_train")
    args = ap.parse_args()
    model, splits = model_and_data(args)
    mc = model.config
    load = lambda path: ShardDataset(path, mc.image_size, mc.in_channels, mc.depth_scale)  # noqa: E731
    counts = load(args.train_dataset).type_counts()
    out = {"checkpoint": args.checkpoint, "train_dataset": args.train_dataset, "datasets": args.datasets,
           "type_counts": counts.tolist(), "stored_counts": bool(model.type_counts.any())}
    model.type_counts.zero_()
    out["head_types"] = pooled_metrics(model, splits)
    model.type_counts.copy_(counts)
    out["with_prior"] = pooled_metrics(model, splits)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
