# @package _global_
# Table I, toy columns: every solver with the same budget and rollout on every toy domain.
#   python -m pipeline.evaluate -m experiment=table1_toy \
#     domain=tiger,extended_tiger,lightdark1d,lightdark2d \
#     solver=random,pomcp,pomcpow,entropy_regularized,active_learning,strug
#   python -m pipeline.table data/sweeps/table1_toy
# Budget: 1000 simulations per decision for every solver. Rollouts: the domain's heuristic_plan from the
# rollout state (the value of knowing the state), the same for every tree solver; random ignores both.
# max_repeat: every tree solver may also repeat a parameterized controller 1, 2, 4 or 8 times inside its
# search (planning.solvers.macro; repeat_actions=continuous, so only lightdark2d's moves take it -- the
# tiger and lightdark1d schemas are finite and unchanged); chosen on tuning seeds >= 10000 (docs/results.md,
# "STRUG search fixes (issue 20)").
episodes: 100
seed: 0
progress: false
solver:
  num_sims: 1000
  rollout: heuristic
  max_repeat: 8
hydra:
  sweep:
    dir: ${paths.data_dir}/sweeps/table1_toy
