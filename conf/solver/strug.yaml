# solver=strug: the fields (and defaults) are those of its frozen config dataclass in
# planning.solvers.registry.SOLVERS["strug"]; override any of them, e.g. solver.num_sims=200.
defaults:
  - /schema/solver/strug@_here_
  - _self_
