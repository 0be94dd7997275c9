"""Contact sheet of a rendered dataset: frames with link masks overlaid and joint axes drawn."""
from __future__ import annotations

import json
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

AXIS_LENGTH = 0.25  # metres drawn along each joint axis


def project(points_camera: np.ndarray, intrinsics: np.ndarray) -> np.ndarray:
    """(N, 3) OpenCV-camera points (metres) -> (N, 2) pixel (u, v)."""
    uvw = points_camera @ intrinsics.T
    return uvw[:, :2] / uvw[:, 2:3]


def _overlay(rgb: np.ndarray, mask: np.ndarray) -> np.ndarray:
    colors = plt.get_cmap("tab10")(np.arange(10))[:, :3]
    out = rgb.astype(np.float32) / 255
    for li in np.unique(mask[mask >= 0]):
        sel = mask == li
        out[sel] = 0.5 * out[sel] + 0.5 * colors[li % 10]
    return out


def contact_sheet(dataset: str | Path, out_png: str | Path, max_frames: int = 16, columns: int = 4) -> Path:
    """Draw up to ``max_frames`` frames of the dataset at ``dataset`` (a render ``out_dir``) into ``out_png``."""
    dataset = Path(dataset)
    manifest_path = dataset / "manifest.json"
    if not manifest_path.is_file():
        raise FileNotFoundError(f"{dataset}: no manifest.json (not a render stage output)")
    manifest = json.loads(manifest_path.read_text())
    tiles = []
    for shard in manifest["shards"]:
        data = np.load(dataset / shard["path"] / "frames.npz")
        frames = json.loads((dataset / shard["path"] / "annotations.json").read_text())["frames"]
        for k, frame in enumerate(frames):
            tiles.append((data["rgb"][k], data["mask"][k], frame))
            if len(tiles) >= max_frames:
                break
        if len(tiles) >= max_frames:
            break
    rows = max(1, -(-len(tiles) // columns))
    fig, axes = plt.subplots(rows, columns, figsize=(2.2 * columns, 2.2 * rows), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (rgb, mask, frame) in zip(axes.ravel(), tiles):
        ax.imshow(_overlay(rgb, mask))
        k = np.array(frame["intrinsics"])
        for ann in frame["links"]:
            o = np.array(ann["origin_camera"])
            a = np.array(ann["axis_camera"])
            (u0, v0), (u1, v1) = project(np.stack([o, o + AXIS_LENGTH * a]), k)
            color = "red" if ann["joint_type"] == "prismatic" else "yellow"
            ax.annotate("", (u1, v1), (u0, v0), arrowprops={"arrowstyle": "->", "color": color, "lw": 1.5})
        ax.set_xlim(0, rgb.shape[1])
        ax.set_ylim(rgb.shape[0], 0)
        ax.set_title(f"{frame['object']} #{frame['image_id']}", fontsize=6)
    return save_figure(fig, out_png, dpi=100)


def save_figure(fig, out_png: str | Path, dpi: int) -> Path:
    """Lay out, write (to a temporary name, then rename: a kill leaves no half file) and close ``fig``."""
    fig.tight_layout()
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    tmp = out_png.with_name(f".{out_png.stem}.tmp-{os.getpid()}.png")
    fig.savefig(tmp, dpi=dpi)
    plt.close(fig)
    os.replace(tmp, out_png)
    return out_png
