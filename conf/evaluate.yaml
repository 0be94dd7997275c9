# The evaluate stage: `python -m pipeline.evaluate domain=<d> solver=<s> episodes=<n> seed=<k>`.
# Schema: pipeline.config_schema.EvaluateConfig (typos in overrides fail). Sweeps: add -m and comma lists,
# e.g. `-m domain=tiger,lightdark1d solver=pomcp,pomcpow` (run 2 at a time by hydra/launcher=local).
defaults:
  - evaluate_schema
  - paths: default
  - domain: tiger
  - solver: pomcp
  - updater: particle_filter
  - hydra: default
  - _self_
  # experiment=<name>: a file in conf/experiment/ that sets a whole study's overrides.
  - experiment: null
  - override hydra/launcher: local

# episodes, seed, progress, resume: defaults and docs in EvaluateConfig.

hydra:
  job:
    config:
      override_dirname:
        # Sweep subdirs are named by the settings that change the numbers, not by display flags.
        exclude_keys: [progress, resume]
