# solver=pomcp: the fields (and defaults) are those of its frozen config dataclass in
# planning.solvers.registry.SOLVERS["pomcp"]; override any of them, e.g. solver.num_sims=200.
defaults:
  - /schema/solver/pomcp@_here_
  - _self_
