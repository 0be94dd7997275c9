# The same sweep on a SLURM cluster through hydra-submitit-launcher (the `cluster` extra; scripts/setup.sh
# installs it):
#   python -m pipeline.evaluate -m hydra/launcher=slurm domain=tiger,lightdark1d solver=pomcp,pomcpow \
#       episodes=100 hydra.launcher.partition=<partition> hydra.launcher.timeout_min=240
# (plain hydra/launcher=submitit_slurm works too, with the plugin's own defaults). One job array, one task per
# sweep point, each writes results.json into its sweep subdir under data/sweeps/; submitit's pickles and logs go
# to <sweep dir>/.submitit/<job id>. The same jobs on this machine: hydra/launcher=submitit_local (every point
# at once, as subprocesses; it ignores cpus_per_task and mem_gb). This file is composed only when selected,
# so it costs nothing where submitit is not installed.
defaults:
  - submitit_slurm
  - _self_
timeout_min: 120
cpus_per_task: 1
tasks_per_node: 1
mem_gb: 4
nodes: 1
array_parallelism: 64
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
