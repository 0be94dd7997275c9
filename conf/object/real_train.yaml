# The real TRAINING split: the shared real objects not in real_val (object=real_val). Models may train on
# them and settings may be tuned on them. Includes the appliances with knobs, buttons and racks.
defaults:
  - partnet_mobility
  - _self_
name: real_train
root: ${paths.assets_dir}
ids: [101943, 11178, 11826, 12428, 24644, 26608, 33457, 35059, 41083, 41085, 45166, 45261, 45526, 45621, 45850,
      46108, 46456, 46490, 46744, 7128]
