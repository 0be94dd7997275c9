# CPU-sized detector: ResNet-18 FPN (64 channels, GroupNorm in the backbone, FPN and mask head) from scratch at
# 128 px, slim box/mask/motion heads, and auxiliary per-pixel segmentation and boundary heads during training.
# Fields and defaults: perception.detector.config.DetectorConfig.
name: rcnn_r18_small
