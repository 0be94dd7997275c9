# Affordance evaluation on held-out objects (collect them with another object.seed). Real objects: collect
# them (conf/collect_interactions.yaml), then
#   python -m pipeline.eval_affordance checkpoint=<ckpt> object=real_val 'dataset=${paths.data_dir}/affordance/real_val'
# object (optional, the object group of the other stages) checks that the dataset holds exactly those objects.
defaults:
  - eval_affordance_schema
  - _self_
  - paths: default
  - hydra: default
  - object: null

checkpoint: ???
dataset: ${paths.data_dir}/affordance/mixed_seed100000_n30
out_dir: ${dirname:${dirname:${checkpoint}}}/eval/${basename:${checkpoint}}_${basename:${dataset}}
