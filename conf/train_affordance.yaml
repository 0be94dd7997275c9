# Affordance (U-Net) training. Defaults: perception.affordance.model.UNetConfig (model.*),
# perception.affordance.train.AffordanceTrainConfig (train.*).
# With the real training split too (collect it first, conf/collect_interactions.yaml; scores: docs/results.md):
#   python -m pipeline.train_affordance 'dataset=[${paths.data_dir}/affordance/mixed_seed0_n120,${paths.data_dir}/affordance/real_train_c6,${paths.data_dir}/affordance/real_train_c6_s1]'
defaults:
  - train_affordance_schema
  - _self_
  - paths: default
  - hydra: default

dataset: ${paths.data_dir}/affordance/mixed_seed0_n120
out_dir: ${paths.data_dir}/affordance_model/unet_${basename:${dataset}}_seed${train.seed}
