"""Evaluate the actionability U-Net: PR-AUC on held-out labels, top-5 vs random pixels executed in simulation.

For every frame of a held-out interaction dataset (its views are replayed from the job's seeds), and each
primitive, the 5 object pixels with the highest predicted actionability and 5 uniformly random object
pixels are pulled in simulation; ``top5_success`` / ``random_success`` are the success rates.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
from tqdm import tqdm  # noqa: E402

from perception.affordance.collect import job_from_dict, scene_views, view_rng  # noqa: E402
from perception.affordance.interactions import PRIMITIVES  # noqa: E402
from perception.affordance.metrics import pr_auc, success_rate  # noqa: E402
from perception.affordance.model import ActionabilityUNet  # noqa: E402
from perception.affordance.train import InteractionDataset  # noqa: E402


@torch.no_grad()
def heatmaps(model: ActionabilityUNet, images: torch.Tensor, batch_size: int = 16) -> np.ndarray:
    """(B, 2, H, W) actionability probabilities of (B, 4, H, W) RGB-D images."""
    model.eval()
    return np.concatenate([torch.sigmoid(model(images[s:s + batch_size])).numpy()
                           for s in range(0, len(images), batch_size)])


def save_heatmap_png(rgb: np.ndarray, heat: np.ndarray, path: Path, title: str = "") -> Path:
    """RGB with the PullH and PullV heatmaps overlaid side by side (the paper's Fig. 3 bottom)."""
    fig, axes = plt.subplots(1, 3, figsize=(9, 3.2))
    axes[0].imshow(rgb)
    axes[0].set_title(title or "RGB")
    for ax, h, name in zip(axes[1:], heat, PRIMITIVES):
        ax.imshow(rgb)
        ax.imshow(h, cmap="jet", alpha=0.5, vmin=0, vmax=1)
        ax.set_title(name)
    for ax in axes:
        ax.axis("off")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    tmp.replace(path)
    return path


def evaluate_affordance(model: ActionabilityUNet, dataset_dir: str | Path, out_dir: Path, rng: np.random.Generator,
                        k: int = 5, heatmap_frames: int = 4, progress: bool = True) -> dict:
    data = InteractionDataset(dataset_dir, model.config.image_size)
    job = job_from_dict(data.manifest["config"])
    heat = heatmaps(model, torch.stack([data.image(i) for i in range(len(data))]))
    labelled = heat[data.frame, data.primitive, data.pixel[:, 0], data.pixel[:, 1]]
    results = {"pr_auc": pr_auc(labelled, data.success), "labels": int(len(data.success)),
               "label_success_rate": float(np.mean(data.success)) if len(data.success) else float("nan")}
    top, rand, f = {p: [] for p in PRIMITIVES}, {p: [] for p in PRIMITIVES}, 0
    objects = list(dict.fromkeys(fr["object_index"] for fr in data.frames))  # stored (shard) order
    for i in tqdm(objects, desc="eval affordance", disable=not progress):
        for view in scene_views(job, i, Path(dataset_dir) / "objects", view_rng(job, i)):
            if not np.array_equal(view.rgb, data.rgb[f]):
                raise RuntimeError(f"{dataset_dir}: replayed view {f} differs from the stored one")
            on_object = np.argwhere(view.mask >= 0)
            for p, primitive in enumerate(PRIMITIVES):
                scores = heat[f, p][view.mask >= 0]
                best = on_object[np.argsort(-scores, kind="stable")[:k]]
                randoms = on_object[rng.choice(len(on_object), size=min(k, len(on_object)), replace=False)]
                top[primitive] += [view.pull(int(r), int(c), primitive, job.pull).success for r, c in best]
                rand[primitive] += [view.pull(int(r), int(c), primitive, job.pull).success for r, c in randoms]
            if f < heatmap_frames:
                save_heatmap_png(view.rgb, heat[f], out_dir / f"heatmap_{f:03d}.png", view.world.desc.name[:24])
            f += 1
    results["top5_success"] = success_rate(sum(top.values(), []))
    results["random_success"] = success_rate(sum(rand.values(), []))
    results["per_primitive"] = {p: {"top5_success": success_rate(top[p]), "random_success": success_rate(rand[p]),
                                    "pr_auc": pr_auc(labelled[data.primitive == j], data.success[data.primitive == j])}
                                for j, p in enumerate(PRIMITIVES)}
    results["executed"] = {"top5": len(sum(top.values(), [])), "random": len(sum(rand.values(), []))}
    return results
