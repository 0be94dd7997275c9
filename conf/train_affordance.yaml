# Affordance (U-Net) training. Defaults: perception.affordance.model.UNetConfig (model.*),
# perception.affordance.train.AffordanceTrainConfig (train.*).
defaults:
  - train_affordance_schema
  - _self_
  - paths: default
  - hydra: default

dataset: ${paths.data_dir}/affordance/mixed_seed0_n120
out_dir: ${paths.data_dir}/affordance_model/unet_${basename:${dataset}}_seed${train.seed}
