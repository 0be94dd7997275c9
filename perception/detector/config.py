"""Frozen configs of the detector: the model, its training, and the belief-time noise model.

These dataclasses are the single place the defaults live; ``pipeline/train_detector.py`` derives its
Hydra schemas from them.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from perception.config_checks import check_at_least, check_positive, check_unit_interval

MOTION_TYPES = ("prismatic", "revolute", "fixed")
"""Motion-type classes of the motion head (URDF ``continuous`` counts as revolute)."""


@dataclass(frozen=True)
class DetectorConfig:
    """Architecture of the detector (a checkpoint only loads into the same config)."""

    backbone: str = "resnet18"
    """torchvision ResNet name for the FPN backbone (resnet18 / resnet34 / resnet50), trained from scratch."""
    norm: str = "group"
    """Backbone normalisation: group (GroupNorm, 32 groups; stable at batch 2-8 from scratch) or batch."""
    image_size: int = 128
    """Square input size, pixels; images of another size are refused (no silent resize)."""
    in_channels: int = 4
    """4: RGB + depth (metres, scaled by ``depth_scale``; the robot's head camera has depth); 3: RGB."""
    depth_scale: float = 0.5
    """Depth is multiplied by this before normalisation (metres -> about unit range)."""
    max_depth: float = 4.0
    """Depth beyond this (the floor out to the far plane, metres) is clamped to it inside the model."""
    num_classes: int = 3
    """Part categories (drawer, door, lid), background excluded."""
    head_norm: bool = True
    """Normalise (``norm``) the FPN's and the mask head's convolutions too, as from-scratch detectors do
    (He et al. 2019, "Rethinking ImageNet Pre-training"); torchvision's default leaves them plain."""
    fpn_channels: int = 64
    """FPN width (torchvision's default is 256): 64 here and in the mask head makes a CPU training step much
    cheaper, so the training budget buys more steps (``benchmarks/detector_step.py``; docs/results.md)."""
    box_head_dim: int = 256
    """Width of the box head's two fully connected layers (torchvision: 1024)."""
    mask_head_channels: int = 64
    """Channels of the mask head's four convolutions (torchvision: 256)."""
    anchor_scale: float = 8.0
    """Smallest anchor side at P2, pixels; P3..P6 double it."""
    rpn_batch_size: int = 128
    """Anchors sampled per image for the RPN loss."""
    box_batch_size: int = 64
    """Proposals sampled per image for the box/mask losses."""
    rpn_pre_nms_train: int = 1000
    """Top-scoring anchors per FPN level kept before the RPN's non-maximum suppression in training."""
    roi_sampling_ratio: int = 1
    """Bilinear samples per RoIAlign bin side in the box, mask and motion poolers (torchvision: 2). At 128 px
    nearly every part pools from P2 with bins of 1-2 feature pixels, so one sample a bin loses little accuracy
    and cuts torchvision's single-threaded CPU RoIAlign backward, a large share of a step (measured:
    ``benchmarks/detector_step.py``, docs/results.md)."""
    detections_per_image: int = 20
    """Maximum detections kept per image."""
    score_threshold: float = 0.05
    """Minimum class score of a detection."""
    nms_iou: float = 0.3
    """Box IoU above which the box head's per-class non-maximum suppression drops the lower-scoring detection
    (inference only; torchvision's 0.5): adjacent drawers and doors barely overlap, so a second box over a part
    is a duplicate. Chosen on a tuning split never reported on (``benchmarks/studies/detector_nms.py``;
    docs/results.md)."""
    flip_tta: bool = True
    """Inference only: also detect on the left-right mirrored image and fuse the two (``tta``; twice the
    network's inference cost; its gain on the tuning split: docs/results.md)."""
    motion_hidden: int = 256
    """Width of the motion head's two fully connected layers."""
    motion_jitter: int = 2
    """Jittered copies of each ground-truth box the motion head also trains on (robust to detection boxes)."""
    semantic_head: bool = True
    """Train an auxiliary per-pixel segmentation head on the finest FPN level (background / body / part
    categories, ``dataset.SEMANTIC_CLASSES``): dense supervision that teaches the from-scratch backbone part
    features faster than the few sampled boxes per image do. Training only; detections do not use it."""
    boundary_head: bool = True
    """With ``semantic_head``: one more output that predicts link boundaries (pixels next to another link or
    the background), the cue that separates adjacent drawers and doors."""
    axis_loss: str = "line"
    """line: 1 - cos^2, sign-free (a hinge's sign depends on its side, which an image barely shows; the belief
    stage orients axes to open toward the viewer); signed: 1 - cos."""

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class TrainConfig:
    """Optimisation of the detector (AdamW, linear warm-up then cosine decay)."""

    steps: int = 4500
    """Optimizer steps, sized for a training of about 45 min on this project's 2-core machine with both threads
    and fused AdamW (wall times vary by host: docs/results.md)."""
    batch_size: int = 4
    """Images per step."""
    lr: float = 6.0e-4
    """Peak learning rate."""
    weight_decay: float = 1.0e-4
    """AdamW weight decay."""
    warmup_steps: int = 100
    """Linear warm-up steps."""
    grad_clip: float = 10.0
    """Gradient norm clip (0 disables)."""
    motion_weight: float = 1.0
    """Weight of the motion-head losses against the Mask R-CNN losses."""
    semantic_weight: float = 2.0
    """Weight of the auxiliary segmentation and boundary losses (``DetectorConfig.semantic_head``,
    ``boundary_head``)."""
    checkpoint_every: int = 250
    """Steps between checkpoints (the last step always writes one)."""
    log_every: int = 20
    """Steps between TensorBoard scalar logs."""
    image_every: int = 200
    """Steps between TensorBoard sample-prediction images (0 disables)."""
    min_pixels: int = 16
    """Parts with fewer visible pixels are not targets."""
    mirror: float = 0.5
    """Probability that a training sample is mirrored left-right (``dataset.mirror``), drawn per sample from
    ``default_rng([seed, step])`` so a resumed run mirrors the same samples; it pays off together with the
    mirror TTA at inference (``DetectorConfig.flip_tta``; measured: docs/results.md)."""
    seed: int = 0
    """Seeds weight init, batch order and the sampling inside Mask R-CNN."""
    init_from: str | None = None
    """A detector checkpoint whose weights start the training (fine-tuning; its optimizer state is not used and
    the motion-type counts are the new data's); None: the seeded random initialisation."""

    def __post_init__(self) -> None:
        check_at_least(self, 1, "steps", "batch_size", "checkpoint_every", "log_every")
        check_at_least(self, 0, "warmup_steps", "image_every", "min_pixels", "seed")
        check_positive(self, "lr")
        check_unit_interval(self, "mirror")


@dataclass(frozen=True)
class NoiseConfig:
    """Noise added when sampling beliefs from the (confidently wrong) detector, as the paper does."""

    image_std: float = 0.02
    """Gaussian noise added to input pixels (images in [0, 1])."""
    class_temperature: float = 2.0
    """Motion types are sampled from softmax(logits / temperature)."""
    class_epsilon: float = 0.05
    """...mixed with a uniform distribution with this weight."""
    axis_std_deg: float = 5.0
    """Std of the random rotation applied to each predicted axis, degrees."""
    origin_std: float = 0.03
    """Std of the Gaussian noise added to each predicted origin, metres (camera frame)."""
    score_threshold: float = 0.5
    """Detections below this score are dropped from a sample."""
