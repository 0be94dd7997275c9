# solver=active_learning: the fields (and defaults) are those of its frozen config dataclass in
# planning.solvers.registry.SOLVERS["active_learning"]; override any of them, e.g. solver.num_sims=200.
defaults:
  - /schema/solver/active_learning@_here_
  - _self_
