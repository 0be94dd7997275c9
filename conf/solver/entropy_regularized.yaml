# solver=entropy_regularized: the fields (and defaults) are those of its frozen config dataclass in
# planning.solvers.registry.SOLVERS["entropy_regularized"]; override any of them, e.g. solver.num_sims=200.
defaults:
  - /schema/solver/entropy_regularized@_here_
  - _self_
