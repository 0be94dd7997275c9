"""OPD metrics of a trained detector with and without mirror test-time augmentation (``model.flip_tta``).

    python benchmarks/studies/detector_tta.py --checkpoint <run>/checkpoints/step_0004500.pt \
        [--datasets data/render/det_heldout,data/render/det_val,data/render/det_test]

The splits are scored pooled, as the eval stage pools a list, axes refined on depth, once detecting on each
image alone and once fusing its detections with those of its mirror image (``perception/detector/tta.py``),
with the seconds each pass took. Prints one JSON line.
"""
from __future__ import annotations

import dataclasses
import json
import time

from detector_common import model_and_data, parser
from perception.detector.evaluate import collect_splits, pooled
from perception.detector.metrics import opd_metrics


def main() -> None:
    args = parser(__doc__.splitlines()[0]).parse_args()
    model, splits = model_and_data(args)
    mc = model.config
    out = {"checkpoint": args.checkpoint, "datasets": args.datasets}
    for name, tta in (("plain", False), ("flip_tta", True)):
        model.config = dataclasses.replace(mc, flip_tta=tta)
        start = time.perf_counter()
        m = opd_metrics(*pooled(collect_splits(model, splits, progress=False)))
        out[name] = {k: round(float(m[k]), 4) for k in ("PDet", "M", "MA", "MAO")} | {
            "seconds": round(time.perf_counter() - start, 1)}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
