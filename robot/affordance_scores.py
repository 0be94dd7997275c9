"""Affordance scores of belief points from the trained pull-actionability U-Net (the pulls' sampling bias)."""
from __future__ import annotations

import numpy as np
import torch

from perception.affordance.evaluate import heatmaps
from perception.belief.particles import KinematicBelief
from perception.observation.visibility import PinholeCamera
from perception.world.camera import Frame


def frame_tensor(frame: Frame) -> torch.Tensor:
    """(1, 4, H, W) float32 RGB in [0, 1] and depth in metres, the U-Net's input."""
    rgb = torch.from_numpy(frame.rgb).permute(2, 0, 1).float() / 255.0
    return torch.cat([rgb, torch.from_numpy(frame.depth).float()[None]])[None]


def point_scores(model, frame: Frame, belief: KinematicBelief) -> np.ndarray:
    """(N,) the larger of the PullH / PullV actionability at each belief point's pixel in ``frame`` (0 for
    points outside the image)."""
    heat = heatmaps(model, frame_tensor(frame))[0].max(axis=0)
    rows, cols, z = PinholeCamera.from_frame(frame).project(belief.points)
    inside = (z > 1e-6) & (rows >= 0) & (rows < heat.shape[0]) & (cols >= 0) & (cols < heat.shape[1])
    out = np.zeros(len(belief.points))
    out[inside] = heat[rows[inside], cols[inside]]
    return out
