# Detector training stage. Every default lives in perception/detector/config.py (DetectorConfig for model.*,
# TrainConfig for train.*), pulled in through pipeline/train_detector.py's schema.
defaults:
  - train_detector_schema
  - _self_
  - paths: default
  - hydra: default
  - model: rcnn_r18_small

dataset: ${paths.data_dir}/render/det_train
out_dir: ${paths.data_dir}/detector/${model.name}_${basename:${dataset}}_seed${train.seed}
device: cpu  # or cuda
num_threads: 1  # torch CPU threads: with another process busy on one of the 2 cores, 2 threads ran a step 10x slower (8.6 s vs 0.85 s)
