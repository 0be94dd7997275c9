# Detector training stage. Every default lives in perception/detector/config.py (DetectorConfig for model.*,
# TrainConfig for train.*), pulled in through pipeline/train_detector.py's schema.
defaults:
  - train_detector_schema
  - _self_
  - paths: default
  - hydra: default
  - model: rcnn_r18_small

dataset: ${paths.data_dir}/render/det_train  # or a list trained on as one set: 'dataset=[<dir>,<dir>]' (out_dir joins their names with +)
out_dir: ${paths.data_dir}/detector/${model.name}_${basename:${dataset}}_seed${train.seed}
device: cpu  # or cuda
num_threads: 0  # torch CPU threads, 0: torch's default (all cores unless OMP_NUM_THREADS is set); set num_threads=1 when another process shares the cores (docs/results.md, "Perception models")
