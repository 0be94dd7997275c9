# Plan stage: judged manipulation episodes (Table I robotics columns). Schema: pipeline/plan.py PlanSchema, whose
# defaults live in the library dataclasses (ManipulationConfig as domain.*, OracleConfig as oracle.*,
# CameraConfig as camera.*, EpisodeSetupConfig). Budget: solver.num_sims (equal for every solver in a study).
#   python -m pipeline.plan task=open_door solver=pomcpow episodes=20
#   python -m pipeline.plan -m experiment=table1_robot task=shelf,open_drawer,open_door solver=random,pomcp,pomcpow,entropy_regularized,active_learning,strug
defaults:
  - plan_schema
  - paths: default
  - solver: strug
  - task: open_drawer
  - object: null  # generated objects of the task's family; object=real_val (or any real group): real objects
  - hydra: default
  - _self_
  - experiment: null
  - override hydra/launcher: local

solver:
  num_sims: 300
# Search settings applied to every solver whose config has the field (so one study compares solvers under
# the same search): heuristic rollouts (the value of knowing the model), HPW, max backups and the most
# visited root action (mean backups let fresh, optimistically rolled-out pulls outrank a deeply explored
# Pick; measured in docs/results.md), observation bins in metres for POMCP's discretisation.
search:
  max_depth: 10
  rollout: heuristic
  hpw: true
  backup: max
  final_action: visits
  action_values: 3
  obs_bin: 0.01
objects_dir: ${paths.data_dir}/objects
out_dir: ${hydra:runtime.output_dir}
hydra:
  job:
    config:
      override_dirname:
        # Sweep subdirs are named by the settings that change the numbers, not by paths or display flags.
        exclude_keys: [progress, resume, out_dir, objects_dir]
