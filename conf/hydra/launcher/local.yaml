# Local parallel sweeps (the default launcher of conf/evaluate.yaml): hydra-joblib-launcher, 2 workers,
# so `python -m pipeline.evaluate -m domain=tiger,lightdark1d solver=pomcp,pomcpow` runs 2 jobs at a time.
# More workers: hydra.launcher.n_jobs=8. Serial: hydra/launcher=basic.
defaults:
  - joblib
  - _self_
n_jobs: 2
