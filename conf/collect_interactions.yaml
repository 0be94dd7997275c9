# Pull-interaction collection: num_objects x configs views, `pixels` movable-link pixels per view, each pulled
# with PullH and PullV. Defaults: perception.affordance.collect.InteractionJob, interactions.PullConfig.
# Training set (default, ~11 min on 2 shared cores): python -m pipeline.collect_interactions
# Held-out set (eval_affordance's default dataset, ~1 min):
#   python -m pipeline.collect_interactions object.seed=100000 num_objects=30 configs=2 num_shards=2
# Real objects at real size (num_objects: the set's size; copies under out_dir/objects/real):
#   python -m pipeline.collect_interactions object=real_val configs=2 num_shards=2 'out_dir=${paths.data_dir}/affordance/real_val'
#   (object=partnet_mobility object.path=<folder>, or object.root=<folder> [object.ids=[...]])
# The real training split (for train_affordance's real-data command), two collections of 5,760 pulls:
#   python -m pipeline.collect_interactions object=real_train configs=6 num_shards=4 'out_dir=${paths.data_dir}/affordance/real_train_c6'
#   python -m pipeline.collect_interactions object=real_train configs=6 num_shards=2 seed=1 'out_dir=${paths.data_dir}/affordance/real_train_c6_s1'
defaults:
  - collect_interactions_schema
  - _self_
  - paths: default
  - hydra: default
  - object: mixed
  - camera: head

shard: null
out_dir: ${paths.data_dir}/affordance/${object.name}_seed${object.seed}_n${num_objects}
