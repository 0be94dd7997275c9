#!/usr/bin/env bash
# Reproducibility check of both trainings (issue 5): the same seed and data, trained twice into two folders,
# evaluated twice; prints whether the two metrics.json and the two final weights agree (minutes here).
#   bash scripts/repro_check.sh detector [steps]     # renders its own small train / held-out sets
#   bash scripts/repro_check.sh affordance [steps]   # needs pipeline.collect_interactions' default train and
#                                                    # held-out sets (see conf/collect_interactions.yaml)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/env.sh
D=data  # paths.data_dir
what=${1:?detector or affordance}; steps=${2:-40}
case "$what" in detector|affordance) ;; *) echo "unknown: $what (detector or affordance)" >&2; exit 2 ;; esac
root=$D/detector; [ "$what" = detector ] || root=$D/affordance_model
rm -rf "$root/repro_a" "$root/repro_b"  # two fresh trainings, never a resume
case "$what" in
  detector)
    python -m pipeline.render object=mixed num_objects=16 configs=1 views=2 num_shards=1 out_dir=$D/render/repro_train
    python -m pipeline.render object=mixed object.seed=100000 seed=1 num_objects=8 configs=1 views=2 num_shards=1 out_dir=$D/render/repro_heldout
    for r in a b; do
      python -m pipeline.train_detector dataset=$D/render/repro_train out_dir=$root/repro_$r train.steps=$steps progress=false
      ck=$(printf "%s/repro_%s/checkpoints/step_%07d.pt" "$root" "$r" "$steps")
      python -m pipeline.eval_detector checkpoint=$ck dataset=$D/render/repro_heldout out_dir=$root/repro_$r/eval real=null progress=false
    done ;;
  affordance)
    for r in a b; do
      python -m pipeline.train_affordance out_dir=$root/repro_$r train.steps=$steps progress=false
      ck=$(printf "%s/repro_%s/checkpoints/step_%07d.pt" "$root" "$r" "$steps")
      python -m pipeline.eval_affordance checkpoint=$ck out_dir=$root/repro_$r/eval progress=false
    done ;;
esac
python - "$root" <<'PY'
import json, sys
from pathlib import Path

import torch

root = Path(sys.argv[1])
a, b = (json.loads((root / f"repro_{r}" / "eval" / "metrics.json").read_text()) for r in "ab")
drop = {"checkpoint", "dataset", "out_dir"}
same = {k: a[k] == b[k] for k in a if k not in drop}
ck = [sorted((root / f"repro_{r}" / "checkpoints").glob("step_*.pt"))[-1] for r in "ab"]
wa, wb = (torch.load(c, map_location="cpu", weights_only=True)["model"] for c in ck)
weights = all(torch.equal(wa[n], wb[n]) for n in wa) and wa.keys() == wb.keys()
print(json.dumps({"identical": all(same.values()), "differs": [k for k, v in same.items() if not v],
                  "weights_identical": weights, "checkpoints": [str(c) for c in ck]}))
PY
