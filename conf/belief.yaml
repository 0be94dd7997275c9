# Belief stage: V head-camera views of each of num_objects closed generated objects (or of every object of a
# real set: object=real_val [object.ids=[...]]) -> M kinematic-model particles (belief_<k>.npz, belief_<k>.png).
# Defaults live in the library dataclasses, pulled in through pipeline/schemas.py's BeliefStageSchema:
# detector.* perception.belief.detector_source.DetectorBeliefConfig (detector.belief.* BeliefConfig,
# detector.noise.* NoiseConfig, detector.refine.* RefineConfig; the plan stage takes the same detector.* node),
# camera.* CameraConfig, scene.* SceneConfig, object.generator.* GeneratorConfig.
defaults:
  - belief_schema
  - paths: default
  - hydra: default
  - object: mixed
  - camera: detector
  - _self_

object:
  # held-out generator seeds: the detector trained on seeds from 0, its held-out set starts here (a real set:
  # real object k draws its random stream from object.seed + k too)
  seed: 100000
detector:
  # a detector checkpoint step_XXXXXXX.pt, or a training run directory (its latest checkpoint)
  checkpoint: ${paths.data_dir}/detector/rcnn_r18_small_det_train_seed0
objects_dir: ${paths.data_dir}/belief/objects
out_dir: ${paths.data_dir}/belief/${object.name}_seed${object.seed}
