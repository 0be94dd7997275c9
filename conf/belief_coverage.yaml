# Belief coverage study: num_objects held-out generated objects (object.seed, object.seed + 1, ...), or a real
# set (object=real_val), every target link the target in turn; coverage.json (its heldout / real section) with
# and without geometric proposals (compare_fractions). object@real=real_val adds a real set beside the generated
# objects (real.ids=[...] to choose). Same groups and defaults as conf/belief.yaml; coverage.* from
# perception.belief.coverage.CoverageConfig.
defaults:
  - belief_coverage_schema
  - paths: default
  - hydra: default
  - object: mixed
  - object@real: null  # object@real=real_val: a real set too (coverage.json's real section)
  - camera: detector
  - _self_

object:
  seed: 100000  # held-out generator seeds (the detector trained on seeds from 0); real object k: seed + k
detector:
  checkpoint: ${paths.data_dir}/detector/rcnn_r18_small_det_train_seed0
objects_dir: ${paths.data_dir}/belief/objects
out_dir: ${paths.data_dir}/belief_coverage/${object.name}_seed${object.seed}_n${num_objects}
draw: false
