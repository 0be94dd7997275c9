# The real VALIDATION split: no model trains on these and nothing is tuned on them; every real-object number
# the README reports is on them. 4 objects with drawers (8 drawers), 7 with revolute doors (9 doors).
defaults:
  - partnet_mobility
  - _self_
name: real_val
root: ${paths.assets_dir}
ids: [40147, 45213, 46236, 23807, 45354, 46197, 7236, 48381]
