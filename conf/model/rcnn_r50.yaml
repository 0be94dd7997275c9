# GPU-sized detector: the full ResNet-50 FPN with torchvision's head widths. Use with device=cuda; for 256 px
# data add model.image_size=256 model.anchor_scale=16 (render, and build beliefs, with camera=detector_256).
name: rcnn_r50
backbone: resnet50
fpn_channels: 256
box_head_dim: 1024
mask_head_channels: 256
motion_hidden: 512
