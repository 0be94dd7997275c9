"""Mask R-CNN (torchvision, from scratch) with OPD's per-part motion heads.

For each part box the motion head predicts, from FPN features pooled in the box:
- ``type_logits`` (3,): prismatic / revolute / fixed (``config.MOTION_TYPES``), at inference combined with
  the training set's type frequencies of the detected category (``type_prior``);
- ``axis`` (3,): unit joint axis, OpenCV camera frame;
- ``origin_params`` (3,): (du, dv, log z), the joint origin's pixel offset from the box centre in box
  widths/heights and its log depth (metres); ``decode_origin`` turns them into a camera-frame point with
  the intrinsics. Predicting origins relative to the box, rather than as raw camera coordinates, makes the
  regression translation-equivariant, which an RGB network needs to locate hinges.
During training the head sees the ground-truth boxes plus jittered copies; at inference, the detections,
with ``DetectorConfig.flip_tta`` fused with those of the mirrored image (``tta``) before the type prior.
"""
from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn
from torchvision.models import resnet
from torchvision.models.detection import MaskRCNN
from torchvision.models.detection.anchor_utils import AnchorGenerator
from torchvision.models.detection.backbone_utils import BackboneWithFPN
from torchvision.models.detection.faster_rcnn import TwoMLPHead
from torchvision.models.detection.faster_rcnn import FastRCNNPredictor
from torchvision.models.detection.mask_rcnn import MaskRCNNHeads, MaskRCNNPredictor
from torchvision.ops import MultiScaleRoIAlign

from perception.detector.config import MOTION_TYPES, DetectorConfig
from perception.detector.tta import fuse, unmirror

IMAGE_MEAN = (0.485, 0.456, 0.406, 0.5)
IMAGE_STD = (0.229, 0.224, 0.225, 0.25)


def fpn_backbone(config: DetectorConfig) -> BackboneWithFPN:
    """A ResNet (random init, every layer trainable) with an FPN of ``config.fpn_channels`` channels."""
    if not hasattr(resnet, config.backbone) or not config.backbone.startswith("resnet"):
        raise ValueError(f"model.backbone={config.backbone!r}: expected a torchvision ResNet name "
                         "(resnet18, resnet34, resnet50, ...)")
    body = getattr(resnet, config.backbone)(weights=None, norm_layer=_norm_layer(config.norm))
    if config.in_channels == 4:
        old = body.conv1
        body.conv1 = nn.Conv2d(4, old.out_channels, old.kernel_size, old.stride, old.padding, bias=False)
    stage = body.inplanes // 8  # channels of layer1 (64 for BasicBlock ResNets, 256 for Bottleneck)
    return BackboneWithFPN(body, {f"layer{i}": str(i - 1) for i in range(1, 5)},
                           [stage * 2 ** i for i in range(4)], config.fpn_channels,
                           norm_layer=_norm_layer(config.norm) if config.head_norm else None)


def _pooler(size: int, config: DetectorConfig) -> MultiScaleRoIAlign:
    """RoIAlign over FPN levels P2-P5 to ``size`` x ``size`` bins."""
    return MultiScaleRoIAlign(["0", "1", "2", "3"], output_size=size, sampling_ratio=config.roi_sampling_ratio)


def _norm_layer(kind: str):
    if kind == "group":
        return lambda channels: nn.GroupNorm(32, channels)
    if kind == "batch":
        return nn.BatchNorm2d
    raise ValueError(f"model.norm={kind!r}: expected 'group' or 'batch'")


class SemanticHead(nn.Module):
    """Per-pixel class logits from the finest FPN level, upsampled to the input size."""

    def __init__(self, channels: int, classes: int):
        super().__init__()
        self.net = nn.Sequential(nn.Conv2d(channels, channels, 3, padding=1), nn.ReLU(), nn.Conv2d(channels, classes, 1))

    def forward(self, p2: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
        return F.interpolate(self.net(p2), size=size, mode="bilinear", align_corners=False)


class MotionHead(nn.Module):
    """Two shared fully connected layers, then type / axis / origin outputs."""

    def __init__(self, in_features: int, hidden: int):
        super().__init__()
        self.fc = nn.Sequential(nn.Flatten(), nn.Linear(in_features, hidden), nn.ReLU(),
                                nn.Linear(hidden, hidden), nn.ReLU())
        self.type_out = nn.Linear(hidden, len(MOTION_TYPES))
        self.axis_out = nn.Linear(hidden, 3)
        self.origin_out = nn.Linear(hidden, 3)

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        h = self.fc(x)
        return {"type_logits": self.type_out(h), "axis": F.normalize(self.axis_out(h), dim=-1, eps=1e-6),
                "origin_params": self.origin_out(h)}


def _per_row(intrinsics: torch.Tensor, n: int) -> torch.Tensor:
    return intrinsics.expand(n, 3, 3) if intrinsics.ndim == 2 else intrinsics


def encode_origin(boxes: torch.Tensor, origin: torch.Tensor, intrinsics: torch.Tensor) -> torch.Tensor:
    """(N, 3) (du, dv, log z) of camera-frame ``origin`` (N, 3) relative to ``boxes`` (N, 4) xyxy pixels.

    intrinsics: (3, 3) or (N, 3, 3) pinhole K, pixels."""
    k = _per_row(intrinsics, len(boxes))
    z = origin[:, 2].clamp(min=1e-3)
    u = origin[:, 0] / z * k[:, 0, 0] + k[:, 0, 2]
    v = origin[:, 1] / z * k[:, 1, 1] + k[:, 1, 2]
    w = (boxes[:, 2] - boxes[:, 0]).clamp(min=1.0)
    h = (boxes[:, 3] - boxes[:, 1]).clamp(min=1.0)
    return torch.stack([(u - (boxes[:, 0] + boxes[:, 2]) / 2) / w, (v - (boxes[:, 1] + boxes[:, 3]) / 2) / h,
                        torch.log(z)], dim=1)


def decode_origin(boxes: torch.Tensor, params: torch.Tensor, intrinsics: torch.Tensor) -> torch.Tensor:
    """Inverse of ``encode_origin``: (N, 3) camera-frame points, metres."""
    k = _per_row(intrinsics, len(boxes))
    w = (boxes[:, 2] - boxes[:, 0]).clamp(min=1.0)
    h = (boxes[:, 3] - boxes[:, 1]).clamp(min=1.0)
    u = (boxes[:, 0] + boxes[:, 2]) / 2 + params[:, 0] * w
    v = (boxes[:, 1] + boxes[:, 3]) / 2 + params[:, 1] * h
    z = torch.exp(params[:, 2].clamp(max=5.0))
    return torch.stack([(u - k[:, 0, 2]) * z / k[:, 0, 0], (v - k[:, 1, 2]) * z / k[:, 1, 1], z], dim=1)


def _jitter(boxes: torch.Tensor, copies: int, size: int) -> torch.Tensor:
    """``boxes`` plus ``copies`` jittered versions (corners moved by up to 10% of the box side)."""
    if copies == 0 or len(boxes) == 0:
        return boxes
    wh = (boxes[:, 2:] - boxes[:, :2]).repeat(1, 2).repeat(copies, 1)
    noise = (torch.rand(wh.shape) * 2 - 1) * 0.1 * wh
    jittered = (boxes.repeat(copies, 1) + noise).clamp(0, size)
    jittered[:, 2:] = torch.maximum(jittered[:, 2:], jittered[:, :2] + 1)
    return torch.cat([boxes, jittered])


def type_prior(type_logits: torch.Tensor, labels: torch.Tensor, counts: torch.Tensor) -> torch.Tensor:
    """The motion head's type logits (N, 3) plus log p(type | category) from the training set's (category + 1,
    type) ``counts``, Laplace-smoothed (``(count + 1) / (row sum + 3)``): the category the box head predicts
    also tells the type where the training data ties them (a drawer slides), and the head decides where it
    does not (a sliding door among hinged ones). An all-zero row adds a constant: the softmax is unchanged."""
    if len(labels) == 0:
        return type_logits
    rows = counts[labels] + 1.0
    return type_logits + torch.log(rows / rows.sum(-1, keepdim=True))


class PartDetector(nn.Module):
    """Mask R-CNN over (B, C, S, S) images in [0, 1] (depth channel in metres) plus the motion head.

    ``forward(images, targets)`` in training returns a dict of losses; in eval mode a list of
    detections per image: ``boxes`` (N, 4) xyxy pixels, ``labels`` (N,) category + 1, ``scores`` (N,),
    ``masks`` (N, 1, S, S) probabilities, ``type_logits`` (N, 3), ``axis`` (N, 3), ``origin_params`` (N, 3).
    """

    def __init__(self, config: DetectorConfig = DetectorConfig()):
        super().__init__()
        self.config = config
        if config.in_channels not in (3, 4):
            raise ValueError(f"model.in_channels={config.in_channels}: expected 3 (RGB) or 4 (RGB-D)")
        if config.boundary_head and not config.semantic_head:
            raise ValueError("model.boundary_head=true is an output of the segmentation head: set "
                             "model.semantic_head=true too (or model.boundary_head=false)")
        if config.axis_loss not in ("line", "signed"):
            raise ValueError(f"model.axis_loss={config.axis_loss!r}: expected 'line' or 'signed'")
        backbone = fpn_backbone(config)
        c_fpn = config.fpn_channels
        sizes = tuple((config.anchor_scale * 2 ** i,) for i in range(5))
        anchors = AnchorGenerator(sizes, ((0.5, 1.0, 2.0),) * 5)
        c = config.in_channels
        self.rcnn = MaskRCNN(
            backbone, num_classes=None, min_size=config.image_size, max_size=config.image_size,
            image_mean=list(IMAGE_MEAN[:c]), image_std=list(IMAGE_STD[:c]), rpn_anchor_generator=anchors,
            rpn_batch_size_per_image=config.rpn_batch_size, box_batch_size_per_image=config.box_batch_size,
            box_detections_per_img=config.detections_per_image, box_score_thresh=config.score_threshold,
            box_nms_thresh=config.nms_iou,
            rpn_pre_nms_top_n_train=config.rpn_pre_nms_train, rpn_post_nms_top_n_train=500, rpn_pre_nms_top_n_test=500,
            rpn_post_nms_top_n_test=300,
            box_roi_pool=_pooler(7, config), mask_roi_pool=_pooler(14, config),
            box_head=TwoMLPHead(c_fpn * 49, config.box_head_dim),
            box_predictor=FastRCNNPredictor(config.box_head_dim, config.num_classes + 1),
            mask_head=MaskRCNNHeads(c_fpn, [config.mask_head_channels] * 4, 1,
                                    norm_layer=_norm_layer(config.norm) if config.head_norm else None),
            mask_predictor=MaskRCNNPredictor(config.mask_head_channels, config.mask_head_channels,
                                             config.num_classes + 1))
        self.motion_pool = _pooler(7, config)
        self.motion_head = MotionHead(c_fpn * 49, config.motion_hidden)
        # classes of dataset.SEMANTIC_CLASSES, plus one link-boundary logit with config.boundary_head
        self.semantic = (SemanticHead(c_fpn, config.num_classes + 2 + int(config.boundary_head))
                         if config.semantic_head else None)
        # (category + 1, motion type) counts of the training set's parts, set by training; all zeros (a
        # checkpoint from before it) leaves the motion head's types as they are (``type_prior``)
        self.register_buffer("type_counts", torch.zeros(config.num_classes + 1, len(MOTION_TYPES)))

    def check_images(self, images: torch.Tensor) -> None:
        """Raise ``ValueError`` unless ``images`` is (B, in_channels, image_size, image_size)."""
        c, s = self.config.in_channels, self.config.image_size
        if images.ndim != 4 or tuple(images.shape[1:]) != (c, s, s):
            raise ValueError(f"images of shape {tuple(images.shape)}: expected (B, {c}, {s}, {s}) "
                             f"(model.image_size={s}, model.in_channels={c}); render at that size")

    def forward(self, images: torch.Tensor, targets: list[dict] | None = None, mirrored: bool = False):
        """Losses in training, detections in eval mode (``mirrored``: the mirror pass of ``flip_tta``)."""
        self.check_images(images)
        if self.config.in_channels == 4:
            far = self.config.max_depth * self.config.depth_scale
            images = torch.cat([images[:, :3], images[:, 3:].clamp(0.0, far)], dim=1)
        rcnn = self.rcnn
        sizes = [tuple(img.shape[-2:]) for img in images]
        image_list, targets_t = rcnn.transform(list(images), targets)
        features = rcnn.backbone(image_list.tensors)
        proposals, rpn_losses = rcnn.rpn(image_list, features, targets_t)
        detections, roi_losses = rcnn.roi_heads(features, proposals, image_list.image_sizes, targets_t)
        if self.training:
            losses = rpn_losses | roi_losses | self._motion_losses(features, image_list.image_sizes, targets_t)
            return losses | self._dense_losses(features["0"], image_list.tensors.shape[-2:], targets_t)
        boxes = [d["boxes"] for d in detections]
        motion = self._motion(features, boxes, image_list.image_sizes)
        detections = rcnn.transform.postprocess(detections, image_list.image_sizes, sizes)
        start = 0
        for det, n in zip(detections, map(len, boxes)):
            for key, value in motion.items():
                det[key] = value[start:start + n]
            start += n
        if mirrored:  # the mirror pass of flip_tta: fused and given the prior by the plain pass
            return detections
        if self.config.flip_tta:
            width, keep = images.shape[-1], self.config.detections_per_image
            flipped = self(images.flip(-1), mirrored=True)
            detections = [fuse(a, unmirror(b, width), keep) for a, b in zip(detections, flipped)]
        for det in detections:
            det["type_logits"] = type_prior(det["type_logits"], det["labels"], self.type_counts)
        return detections

    def _motion(self, features, boxes: list[torch.Tensor], image_sizes) -> dict[str, torch.Tensor]:
        if sum(len(b) for b in boxes) == 0:
            dev = next(self.parameters()).device
            return {"type_logits": torch.zeros(0, 3, device=dev), "axis": torch.zeros(0, 3, device=dev),
                    "origin_params": torch.zeros(0, 3, device=dev)}
        return self.motion_head(self.motion_pool(features, boxes, image_sizes))

    def _dense_losses(self, p2: torch.Tensor, size, targets: list[dict]) -> dict[str, torch.Tensor]:
        """The auxiliary per-pixel losses (``semantic_head``, ``boundary_head``); none without the head."""
        if self.semantic is None:
            return {}
        if any("semantic" not in t for t in targets):
            raise ValueError("model.semantic_head=true needs targets with a 'semantic' map (perception.detector."
                             "dataset.ShardDataset makes them); set model.semantic_head=false otherwise")
        target = torch.stack([t["semantic"] for t in targets])
        logits = self.semantic(p2, size)[..., :target.shape[-2], :target.shape[-1]]
        classes = self.config.num_classes + 2
        out = {"loss_semantic": F.cross_entropy(logits[:, :classes], target)}
        if self.config.boundary_head:
            edge = torch.stack([t["boundary"] for t in targets]).float()
            out["loss_boundary"] = F.binary_cross_entropy_with_logits(logits[:, classes], edge)
        return out

    def _motion_losses(self, features, image_sizes, targets: list[dict]) -> dict[str, torch.Tensor]:
        copies = self.config.motion_jitter
        boxes = [_jitter(t["boxes"], copies, self.config.image_size) for t in targets]
        out = self._motion(features, boxes, image_sizes)
        rep = lambda key: torch.cat([t[key].repeat((copies + 1,) + (1,) * (t[key].ndim - 1)) for t in targets])  # noqa: E731
        types, axes, origins = rep("motion_type"), rep("axis"), rep("origin")
        k = torch.cat([t["intrinsics"].expand(len(t["boxes"]) * (copies + 1), 3, 3) for t in targets])
        zero = out["axis"].sum() * 0.0
        if len(types) == 0:
            return {"loss_motion_type": zero, "loss_axis": zero, "loss_origin": zero}
        loss_type = F.cross_entropy(out["type_logits"], types)
        movable = types != MOTION_TYPES.index("fixed")
        cos = (out["axis"][movable] * axes[movable]).sum(-1)
        cos = cos ** 2 if self.config.axis_loss == "line" else cos
        loss_axis = (1 - cos).mean() if movable.any() else zero
        revolute = types == MOTION_TYPES.index("revolute")
        if revolute.any():
            # Encoded in the (jittered) box the head saw, so every copy points at the same 3-D point.
            target = encode_origin(torch.cat(boxes)[revolute], origins[revolute], k[revolute])
            pred = out["origin_params"][revolute]
            loss_origin = F.smooth_l1_loss(pred, target, beta=0.1)
        else:
            loss_origin = zero
        return {"loss_motion_type": loss_type, "loss_axis": loss_axis, "loss_origin": loss_origin}
