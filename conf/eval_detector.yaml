# Detector evaluation stage: metrics.json with PDet / M / MA / MAO on a held-out dataset and on a real set.
# model (absent) takes the checkpoint's own config; +model=<name> insists the checkpoint matches it.
# real: a real set of the object group, at real-world size (default the validation split real_val; another one:
# object@real=real_train, or object@real=partnet_mobility real.root=<folder> [real.ids=[...]]; real=null: none).
defaults:
  - eval_detector_schema
  - _self_
  - paths: default
  - hydra: default
  - object@real: real_val

checkpoint: ???
dataset: ${paths.data_dir}/render/det_heldout
# next to the run: <run>/eval/<checkpoint>_<dataset>/metrics.json
out_dir: ${dirname:${dirname:${checkpoint}}}/eval/${basename:${checkpoint}}_${basename:${dataset}}
real_dir: ${paths.data_dir}/render/det_real  # rendered real objects, <copy>_<px>px[_fov<deg>] each (resumable)
objects_dir: ${real_dir}/objects  # the real-size copies (objects_dir/real/<id>-<hash>)
