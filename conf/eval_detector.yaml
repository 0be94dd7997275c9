# Detector evaluation stage: metrics.json with PDet / M / MA / MAO on a held-out dataset and on real assets.
# model (absent) takes the checkpoint's own config; +model=<name> insists the checkpoint matches it.
defaults:
  - eval_detector_schema
  - _self_
  - paths: default
  - hydra: default

checkpoint: ???
dataset: ${paths.data_dir}/render/det_heldout
# next to the run: <run>/eval/<checkpoint>_<dataset>/metrics.json
out_dir: ${dirname:${dirname:${checkpoint}}}/eval/${basename:${checkpoint}}_${basename:${dataset}}
real_dir: ${paths.data_dir}/render/det_real
