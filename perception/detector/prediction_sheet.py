"""A picture of what the detector sees: per frame, the ground-truth links beside the detections (masks,
joint axes, motion type and score), for eval_detector's held-out and real sets."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from perception.dataset.preview import project, save_figure  # noqa: E402

AXIS_LENGTH = 0.2
"""Metres drawn along each joint axis."""
TYPE_COLORS = {0: "red", 1: "yellow", 2: "white"}
"""Arrow colour by motion type index (prismatic, revolute, fixed), as in the dataset preview."""
MIN_SCORE = 0.5
"""Detections drawn: score at least this."""


def _overlay(rgb: np.ndarray, masks: np.ndarray) -> np.ndarray:
    colors = plt.get_cmap("tab10")(np.arange(10))[:, :3]
    out = rgb.astype(np.float32).copy()
    for n, mask in enumerate(masks):
        out[mask] = 0.45 * out[mask] + 0.55 * colors[n % 10]
    return out


def _axes(ax, origins: np.ndarray, axes: np.ndarray, types: np.ndarray, intrinsics: np.ndarray) -> None:
    for o, a, t in zip(origins, axes, types):
        if o[2] <= 0.05:
            continue
        (u0, v0), (u1, v1) = project(np.stack([o, o + AXIS_LENGTH * a]), intrinsics)
        ax.annotate("", (u1, v1), (u0, v0), arrowprops={"arrowstyle": "->", "color": TYPE_COLORS.get(int(t), "white"),
                                                        "lw": 1.2})


def prediction_sheet(frames: list[tuple[np.ndarray, np.ndarray, dict, dict, str]], out_png: str | Path,
                     columns: int = 4) -> Path:
    """Draw ``frames`` (rgb (H, W, 3) in [0, 1], intrinsics (3, 3), ground truth and detections as
    ``perception.detector.evaluate.collect`` gives them, a title) as truth | detections pairs into ``out_png``."""
    rows = max(1, -(-len(frames) // columns))
    fig, grid = plt.subplots(rows, 2 * columns, figsize=(2.0 * 2 * columns, 2.15 * rows), squeeze=False)
    for ax in grid.ravel():
        ax.axis("off")
    for n, (rgb, k, gt, det, title) in enumerate(frames):
        left, right = grid[n // columns, 2 * (n % columns)], grid[n // columns, 2 * (n % columns) + 1]
        left.imshow(_overlay(rgb, gt["masks"]))
        _axes(left, gt["origin"], gt["axis"], gt["motion_type"], k)
        left.set_title(f"{title}: truth ({len(gt['masks'])})", fontsize=6)
        keep = det["scores"] >= MIN_SCORE
        right.imshow(_overlay(rgb, det["masks"][keep]))
        _axes(right, det["origin"][keep], det["axis"][keep], det["motion_type"][keep], k)
        right.set_title(f"detected ({int(keep.sum())})", fontsize=6)
        for ax in (left, right):
            ax.set_xlim(0, rgb.shape[1])
            ax.set_ylim(rgb.shape[0], 0)
    return save_figure(fig, out_png, dpi=110)
