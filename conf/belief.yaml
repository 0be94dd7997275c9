# Belief stage: V head-camera views of one closed object -> M kinematic-model particles (belief.npz, belief.png).
# Defaults live in the library dataclasses, pulled in through pipeline/belief.py's schema:
# belief.* perception.belief.config.BeliefConfig, noise.* perception.detector.config.NoiseConfig,
# camera.* CameraConfig, scene.* SceneConfig, object.generator.* GeneratorConfig; views, seed: the schema.
defaults:
  - belief_schema
  - paths: default
  - hydra: default
  - object: mixed
  - camera: detector
  - _self_

object:
  seed: 100000  # held-out generator seeds: the detector trained on seeds from 0, its held-out set starts here
# a detector checkpoint step_XXXXXXX.pt, or a training run directory (its latest checkpoint)
checkpoint: ${paths.data_dir}/detector/rcnn_r18_small_det_train_seed0
objects_dir: ${paths.data_dir}/belief/objects
out_dir: ${paths.data_dir}/belief/${object.name}_seed${object.seed}
