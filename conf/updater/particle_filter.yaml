# updater=particle_filter: fields and defaults of planning.core.updater.ParticleFilterConfig.
# n_particles also sizes the initial belief.
defaults:
  - /schema/updater/particle_filter@_here_
  - _self_
