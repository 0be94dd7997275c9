# @package hydra
job:
  chdir: false
run:
  dir: ${paths.data_dir}/runs/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
sweep:
  dir: ${paths.data_dir}/sweeps/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
  subdir: ${hydra.job.override_dirname}
