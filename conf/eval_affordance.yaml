# Affordance evaluation on held-out objects (collect them with another object.seed).
defaults:
  - eval_affordance_schema
  - _self_
  - paths: default
  - hydra: default

checkpoint: ???
dataset: ${paths.data_dir}/affordance/mixed_seed100000_n30
out_dir: ${dirname:${dirname:${checkpoint}}}/eval/${basename:${checkpoint}}_${basename:${dataset}}
