# CPU-sized detector: ResNet-18 FPN (128 channels) from scratch at 128 px, slim box/mask/motion heads.
# Fields and defaults: perception.detector.config.DetectorConfig.
name: rcnn_r18_small
