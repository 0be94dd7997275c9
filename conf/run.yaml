# The main job (pipeline/run.py): [render -> train detector] -> render held-out objects -> score the detector
# -> collect interactions -> train affordance -> beliefs (generated and real held-out objects) -> plan, each
# stage the stage's own command with the overrides below (plus the links between them).
# The embedded default is CPU-sized (minutes on 2 cores) and uses the detector the repository ships
# (checkpoints/detector_r18_small.pt; its .json card says how it was made and what it scored): a detector
# trained in minutes on 2 cores finds too little for the robot to succeed. experiment=from_scratch trains
# one in the run instead (the render and train_detector lists below); experiment=run_full sets the documented
# full sizes and device=cuda (conf/experiment/run_full.yaml). Each stages.<name> list replaces the one below;
# stages.belief_real=null plans on the generated objects only. The run ends with <out_dir>/report.html (one
# self-contained page) and summary.json.
defaults:
  - run_schema
  - paths: default
  - hydra: default
  - task: open_drawer
  - _self_
  - experiment: null

planner: strug
detector: ${paths.root}/checkpoints/detector_r18_small.pt  # null: render and train one in the run
device: cpu
out_dir: ${paths.data_dir}/pipeline
stages:
  render: [object=mixed, num_objects=8, configs=2, views=3, num_shards=2]
  train_detector: [train.steps=120, train.checkpoint_every=60, train.image_every=0, train.warmup_steps=20]
  # objects no detector trained on (generated held-out seeds) and one real validation object
  render_heldout: [object=mixed, object.seed=100000, seed=1, num_objects=4, configs=1, views=2, num_shards=1]
  eval_detector: ['real.ids=[40147]', real_configs=2, real_views=2, sheet_frames=2]
  collect_interactions: [object=mixed, num_objects=4, configs=2, pixels=16, num_shards=2]
  train_affordance: [train.steps=120, train.checkpoint_every=60]
  belief: [detector.views=3, detector.belief.num_particles=20, num_objects=3]  # held-out generated objects
  belief_real: [object=real_val, 'object.ids=[40147]', detector.views=3, detector.belief.num_particles=20]
  plan: [episodes=4, solver.num_sims=200, draw_episodes=4]  # one episode per belief file
