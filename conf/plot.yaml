# The plot stage: `python -m pipeline.plot [domain=lightdark2d] [solvers=[pomcpow,entropy_regularized,strug]]`.
# Schema: pipeline.plot.PlotConfig. One seeded episode per solver, drawn as the paper's Fig. 2.
defaults:
  - plot_schema
  - paths: default
  - domain: lightdark2d
  - solver: pomcp
  - updater: particle_filter
  - hydra: default
  - _self_
