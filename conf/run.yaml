# The main job (pipeline/run.py): assets -> render -> train detector -> collect interactions -> train affordance
# -> belief -> plan, each stage the stage's own command with the overrides below (plus the links between them).
# The embedded default is CPU-sized (minutes on 2 cores): small data, short trainings, a few planned episodes;
# such tiny models are weak, and the README's results come from the full runs: experiment=run_full sets the
# documented full sizes and device=cuda (conf/experiment/run_full.yaml). Each stages.<name> list replaces the
# one below. The run ends with <out_dir>/report.html (one self-contained page) and summary.json.
defaults:
  - run_schema
  - paths: default
  - hydra: default
  - task: open_drawer
  - _self_
  - experiment: null

planner: strug
device: cpu
out_dir: ${paths.data_dir}/pipeline
stages:
  render: [object=mixed, num_objects=8, configs=2, views=3, num_shards=2]
  train_detector: [train.steps=120, train.checkpoint_every=60, train.image_every=0, train.warmup_steps=20]
  collect_interactions: [object=mixed, num_objects=4, configs=2, pixels=16, num_shards=2]
  train_affordance: [train.steps=120, train.checkpoint_every=60]
  belief: [detector.views=3, detector.belief.num_particles=20, num_objects=2]  # one belief per plan episode
  plan: [episodes=2, solver.num_sims=200, draw_episodes=2]
