# Pull-interaction collection: num_objects x configs views, `pixels` movable-link pixels per view, each pulled
# with PullH and PullV. Defaults: perception.affordance.collect.InteractionJob, interactions.PullConfig.
defaults:
  - collect_interactions_schema
  - _self_
  - paths: default
  - hydra: default
  - object: mixed
  - camera: head

shard: null
out_dir: ${paths.data_dir}/affordance/${object.name}_seed${object.seed}
