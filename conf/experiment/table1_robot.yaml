# @package _global_
# Table I, robotics columns: every solver with the same budget and search settings on the three manipulation
# tasks, every episode judged in SAPIEN physics on a held-out generated object.
#   python -m pipeline.plan -m experiment=table1_robot task=shelf,open_drawer,open_door \
#     solver=random,pomcp,pomcpow,entropy_regularized,active_learning,strug
#   python -m pipeline.table data/sweeps/table1_robot
# Belief: the oracle's (truth plus structured errors: 40% of particles keep each true joint, the rest tilt it
# by 15-40 degrees or flip its type), so the columns measure planning, not the CPU-trained detector; add
# belief=detector detector.checkpoint=<ckpt> for the full system.
episodes: 20
seed: 0
progress: false
draw_episodes: 0
solver:
  num_sims: 300
hydra:
  sweep:
    dir: ${paths.data_dir}/sweeps/table1_robot
