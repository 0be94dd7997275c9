"""A picture of a belief: the observed cloud with every particle's joint axes, from the front and from above,
and (where given) over the first view's image. Prismatic axes blue, revolute red, fixed grey.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from perception.belief.particles import FIXED, JOINT_TYPES, PRISMATIC, REVOLUTE, KinematicBelief  # noqa: E402

TYPE_COLORS = {PRISMATIC: "tab:blue", REVOLUTE: "tab:red", FIXED: "0.5"}


def axis_segments(belief: KinematicBelief, length: float = 0.25) -> tuple[np.ndarray, np.ndarray]:
    """(M * K, 2, 3) world line segments of every particle's joint of every link, and their (M * K,) types:
    revolute axes centred on their origin, prismatic / fixed ones from the origin along the axis (metres)."""
    types = belief.joint_type.reshape(-1)
    origin, axis = belief.origin.reshape(-1, 3), belief.axis.reshape(-1, 3)
    start = np.where((types == REVOLUTE)[:, None], origin - 0.5 * length * axis, origin)
    end = np.where((types == REVOLUTE)[:, None], origin + 0.5 * length * axis, origin + length * axis)
    return np.stack([start, end], axis=1), types


def _draw(ax, cloud_2d: np.ndarray, segment_of: np.ndarray, lines_2d: np.ndarray, types: np.ndarray,
          alpha: float) -> None:
    ax.scatter(cloud_2d[:, 0], cloud_2d[:, 1], s=1, c="0.8", linewidths=0)
    for k in range(segment_of.max() + 1):
        pts = cloud_2d[segment_of == k]
        ax.scatter(pts[:, 0], pts[:, 1], s=2, linewidths=0, color=plt.cm.tab10(k % 10), alpha=0.6)
    for t, color in TYPE_COLORS.items():
        sel = types == t
        if sel.any():
            ax.add_collection(LineCollection(lines_2d[sel], colors=color, alpha=alpha, linewidths=1.0,
                                             label=f"{JOINT_TYPES[t]} ({int(sel.sum())})"))
    ax.set_aspect("equal")
    ax.autoscale()


def draw_belief(belief: KinematicBelief, path: str | Path, image: np.ndarray | None = None,
                title: str = "") -> Path:
    """Write ``path`` (PNG): front (world -y right, z up) and top (x, y) projections of the cloud, coloured
    by candidate link, with all particles' axes; with ``image`` (H, W, 3) uint8, view 0's image with the
    axes projected into it."""
    lines, types = axis_segments(belief)
    alpha = float(np.clip(20.0 / max(belief.num_particles, 1), 0.03, 0.6))
    segment_of = np.where(belief.segments.any(axis=0), belief.segments.argmax(axis=0), -1)
    panels = 3 if image is not None else 2
    fig, axes = plt.subplots(1, panels, figsize=(5.5 * panels, 5.2))
    pts = belief.points
    _draw(axes[0], np.c_[-pts[:, 1], pts[:, 2]], segment_of, np.stack([-lines[..., 1], lines[..., 2]], -1), types,
          alpha)
    axes[0].set(title="front (from -x)", xlabel="-y (m)", ylabel="z (m)")
    _draw(axes[1], pts[:, :2], segment_of, lines[..., :2], types, alpha)
    axes[1].set(title="top", xlabel="x (m)", ylabel="y (m)")
    axes[1].legend(loc="upper right", fontsize=8)
    if image is not None:
        cam = belief.camera(0)
        rows, cols, z = cam.project(lines.reshape(-1, 3))
        ok = (z > 0).reshape(-1, 2).all(axis=1)
        uv = np.stack([cols, rows], axis=1).reshape(-1, 2, 2).astype(np.float64)
        axes[2].imshow(image)
        for t, color in TYPE_COLORS.items():
            sel = ok & (types == t)
            if sel.any():
                axes[2].add_collection(LineCollection(uv[sel], colors=color, alpha=alpha, linewidths=1.0))
        axes[2].set(title="view 0", xlim=(0, image.shape[1]), ylim=(image.shape[0], 0))
    fig.suptitle(title or f"{belief.num_particles} particles, {belief.num_links} candidate links")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)
    return path
