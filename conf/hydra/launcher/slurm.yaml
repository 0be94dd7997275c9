# The same sweep on a SLURM cluster through hydra-submitit-launcher (pip install -e '.[cluster]'):
#   python -m pipeline.evaluate -m hydra/launcher=slurm domain=tiger,lightdark1d solver=pomcp,pomcpow \
#       episodes=100 hydra.launcher.partition=<partition> hydra.launcher.timeout_min=240
# (plain hydra/launcher=submitit_slurm works too, with the plugin's own defaults). One SLURM job per
# sweep point, each writes results.json into its sweep subdir under data/sweeps/. This file is composed only
# when selected, so it costs nothing where submitit is not installed.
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
