# @package _global_
# The main job at the README's full sizes, on a GPU (pipeline.run only; other stages have no `stages` key):
#   python -m pipeline.run experiment=run_full [task=open_door] [planner=pomcpow]
# Each list replaces the CPU-sized one of conf/run.yaml; the numbers are the documented full runs:
#   render: the detector's data (README "Stages"; docs/results.md: 6,000 frames of 1,500 objects)
#   train_detector: the default detector's 4,500 steps (README "Results": pooled held-out PDet 0.852 / MA 0.766)
#   render_heldout / eval_detector: the held-out split det_heldout (30 objects) and every real validation object
#   collect_interactions / train_affordance: the affordance model's 120 objects, 17,280 pulls, 1,500 steps
#   belief: the belief stage's own defaults (3 views, 100 particles; docs/results.md "Beliefs"), one per episode;
#     belief_real: every real validation object
#   plan: the Table I robotics study's 20 episodes and 300 simulations per decision
device: cuda
detector: null  # trained in the run at the sizes below
stages:
  render: [object=mixed, num_objects=1500, configs=2, views=2, num_shards=10]
  train_detector: [train.steps=4500]
  render_heldout: [object=mixed, object.seed=100000, seed=1, num_objects=30, configs=2, views=2, num_shards=2]
  eval_detector: [sheet_frames=2]  # every real validation object
  collect_interactions: [object=mixed, num_objects=120, configs=3, pixels=24, num_shards=4]
  train_affordance: [train.steps=1500]
  belief: [detector.views=3, detector.belief.num_particles=100, num_objects=20]
  belief_real: [object=real_val, detector.views=3, detector.belief.num_particles=100]
  plan: [episodes=20, solver.num_sims=300, draw_episodes=4]
