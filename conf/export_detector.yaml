# Export a detector checkpoint as the small float16, weights-only file the main job ships (pipeline/export_detector.py).
defaults:
  - export_detector_schema
  - _self_
  - paths: default
  - hydra: default

checkpoint: ???  # a training run dir or step_XXXXXXX.pt
metrics: null  # eval_detector's metrics.json of that checkpoint, recorded in <out>.json
out: ${paths.root}/checkpoints/detector_r18_small.pt
