"""Detections as plain arrays, and the noisy sampler the belief stage uses (``Predictor.predict``).

The paper notes the trained detector is confidently wrong, so beliefs are built from several noisy
passes: Gaussian noise on the input image, motion types sampled from a tempered, epsilon-mixed softmax,
axes rotated by a random small angle, origins shifted by Gaussian noise (``NoiseConfig``).
"""
from __future__ import annotations

import numpy as np
import torch

from perception.detector.config import NoiseConfig
from perception.detector.model import PartDetector, decode_origin
from perception.detector.refine import RefineConfig, refine_detections


def detections_to_numpy(det: dict, intrinsics: np.ndarray, mask_threshold: float = 0.5) -> dict:
    """One image's model output as numpy: ``masks`` (N, H, W) bool, ``labels`` (N,) category + 1,
    ``scores`` (N,), ``type_probs`` (N, 3), ``motion_type`` (N,), ``axis`` (N, 3) unit and ``origin`` (N, 3)
    (camera frame, metres)."""
    k = torch.tensor(np.array(intrinsics, dtype=np.float32), device=det["boxes"].device)
    origin = decode_origin(det["boxes"], det["origin_params"], k) if len(det["boxes"]) else det["origin_params"]
    probs = torch.softmax(det["type_logits"], dim=-1)
    return {"boxes": det["boxes"].cpu().numpy(), "masks": (det["masks"][:, 0] > mask_threshold).cpu().numpy(),
            "labels": det["labels"].cpu().numpy(), "scores": det["scores"].cpu().numpy(),
            "type_probs": probs.cpu().numpy(), "motion_type": probs.argmax(-1).cpu().numpy(),
            "axis": det["axis"].cpu().numpy(), "origin": origin.cpu().numpy()}


@torch.no_grad()
def detect(model: PartDetector, images: torch.Tensor, intrinsics: np.ndarray, device: str = "cpu",
           batch_size: int = 8, depth: np.ndarray | None = None, refine: RefineConfig = RefineConfig()) -> list[dict]:
    """Plain detections (``detections_to_numpy``) for (B, C, S, S) images; intrinsics (3, 3) or (B, 3, 3).

    With ``depth`` (B, S, S) metres the axes and origins are refined on it and the RGB channels
    (``refine.refine_detections``; the head's own outputs stay as ``axis_head`` / ``origin_head``)."""
    model.eval()
    k = np.broadcast_to(np.asarray(intrinsics), (len(images), 3, 3))
    out = []
    for s in range(0, len(images), batch_size):
        for j, det in enumerate(model(images[s:s + batch_size].to(device))):
            det = detections_to_numpy(det, k[s + j])
            if depth is not None:
                det = refine_detections(det, depth[s + j], k[s + j], refine, _rgb(images[s + j]))
            out.append(det)
    return out


def _rgb(image: torch.Tensor) -> np.ndarray:
    """(H, W, 3) float RGB in [0, 1] of a (C, H, W) model input."""
    return image[:3].permute(1, 2, 0).cpu().numpy()


def _rotate_small(axes: np.ndarray, std_deg: float, rng: np.random.Generator) -> np.ndarray:
    """Each unit axis (N, 3) rotated about a random perpendicular by an angle ~ N(0, std_deg)."""
    if len(axes) == 0 or std_deg == 0:
        return axes
    perp = np.cross(axes, rng.normal(size=axes.shape))
    perp /= np.maximum(np.linalg.norm(perp, axis=1, keepdims=True), 1e-12)
    angle = np.deg2rad(rng.normal(0.0, std_deg, size=(len(axes), 1)))
    return np.cos(angle) * axes + np.sin(angle) * perp


class Predictor:
    """Samples noisy detection sets from a trained ``PartDetector``.

    intrinsics: (3, 3) pinhole K of the images, pixels.
    """

    def __init__(self, model: PartDetector, intrinsics: np.ndarray, noise: NoiseConfig = NoiseConfig(),
                 device: str = "cpu", refine: RefineConfig = RefineConfig()):
        self.model, self.intrinsics, self.noise, self.device = model.eval(), np.asarray(intrinsics), noise, device
        self.refine = refine

    def predict(self, images: torch.Tensor | np.ndarray, n_samples: int, rng: np.random.Generator,
                depth: np.ndarray | None = None) -> list[list[dict]]:
        """``out[b][s]``: sample ``s`` of image ``b``, a dict as ``detections_to_numpy`` with only the
        detections scoring >= ``noise.score_threshold`` and noisy ``motion_type`` / ``axis`` / ``origin``.

        images: (B, C, S, S) float in [0, 1] (torch or numpy) or (B, S, S, 3) uint8 RGB.
        depth: (B, S, S) metres, or None: each sample's axes and origins are refined on it for its sampled
        motion types (``refine.refine_detections``) before the axis and origin noise.
        """
        images = _as_tensor(images)
        self.model.check_images(images)
        nz = self.noise
        out: list[list[dict]] = [[] for _ in range(len(images))]
        for _ in range(n_samples):
            noise = torch.from_numpy(rng.normal(0.0, nz.image_std, size=images.shape).astype(np.float32))
            noisy = images.clone()
            noisy[:, :3] = (noisy[:, :3] + noise[:, :3]).clamp(0, 1)
            for b, det in enumerate(detect(self.model, noisy, self.intrinsics, self.device)):
                keep = det["scores"] >= nz.score_threshold
                det = {k: v[keep] for k, v in det.items()}
                logits = np.log(np.maximum(det["type_probs"], 1e-12)) / nz.class_temperature
                p = np.exp(logits - logits.max(-1, keepdims=True))
                p = (1 - nz.class_epsilon) * p / p.sum(-1, keepdims=True) + nz.class_epsilon / p.shape[-1]
                det["motion_type"] = np.array([rng.choice(len(q), p=q) for q in p], dtype=np.int64)
                if depth is not None:
                    det = refine_detections(det, depth[b], self.intrinsics, self.refine, _rgb(images[b]))
                det["axis"] = _rotate_small(det["axis"], nz.axis_std_deg, rng)
                det["origin"] = det["origin"] + rng.normal(0.0, nz.origin_std, size=det["origin"].shape)
                out[b].append(det)
        return out


def _as_tensor(images) -> torch.Tensor:
    if isinstance(images, np.ndarray):
        if images.dtype == np.uint8 and images.ndim == 4 and images.shape[-1] == 3:
            return torch.from_numpy(images).permute(0, 3, 1, 2).float() / 255.0
        images = torch.from_numpy(np.asarray(images, dtype=np.float32))
    return images.float()
