# solver=pomcpow: the fields (and defaults) are those of its frozen config dataclass in
# planning.solvers.registry.SOLVERS["pomcpow"]; override any of them, e.g. solver.num_sims=200.
defaults:
  - /schema/solver/pomcpow@_here_
  - _self_
