# Render (dataset) stage: num_objects x configs (joint configurations) x views frames, in num_shards shards.
# Defaults of every field live in the library dataclasses (RenderJob, SceneConfig, CameraConfig,
# GeneratorConfig) through pipeline/render.py's schema; override any of them here or on the command line:
# seed, num_objects, configs, views, open_probability, num_shards, scene.*, camera.*, object.generator.*
# Real objects: python -m pipeline.render object=real_train configs=2 views=2 (or object=partnet_mobility
# object.root=<folder> [object.ids=[...]] / object.path=<folder>): every object of the set at real size,
# copies under out_dir/objects/real; num_objects is the set's size, at most that many shards.
defaults:
  - render_schema
  - _self_
  - paths: default
  - hydra: default
  - object: mixed
  - camera: detector
  - override hydra/launcher: joblib

lighting: fixed  # fixed | random: per-object jittered ambient/key/fill lights (domain randomisation)
shard: null  # null: every shard in this process; -m shard=0,1 runs them in parallel (joblib)
out_dir: ${paths.data_dir}/render/${object.name}_seed${object.seed}
hydra:
  job:
    config:
      override_dirname:
        # Sweep subdirs are named by the settings that change the numbers, not by paths or display flags.
        exclude_keys: [progress, resume, out_dir, objects_dir]
