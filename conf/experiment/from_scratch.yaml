# @package _global_
# The main job with nothing reused from the repository: the detector is rendered for and trained in the run
# (conf/run.yaml's render and train_detector lists, CPU-sized) instead of the shipped checkpoint.
#   python -m pipeline.run experiment=from_scratch
detector: null
