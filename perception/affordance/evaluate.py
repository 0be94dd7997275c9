"""Evaluate the actionability U-Net: PR-AUC on held-out labels, top-5 vs random pixels executed in simulation.

For every frame of a held-out interaction dataset (its views are replayed from the job's seeds), the 5 best
actions of the combined heatmap (the paper's Fig. 3 bottom: per object pixel the larger of the PullH / PullV
actionability, pulled with that primitive; what the planner's pull sampling uses) and 5 random actions are
pulled in simulation: ``top5_success`` / ``random_success`` (the headline). ``random_pixel_success`` isolates
the pixel choice (random pixels, each with the primitive the model prefers there); ``per_primitive`` is
Where2Act's per-primitive protocol. ``DEFINITIONS`` states every metric; it is written into metrics.json.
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
from perception.config_checks import strict_dumps  # noqa: E402


@torch.no_grad()
def heatmaps(model: ActionabilityUNet, images: torch.Tensor, batch_size: int = 16) -> np.ndarray:
    """(B, 2, H, W) actionability probabilities of (B, 4, H, W) RGB-D images."""
    model.eval()
    device = next(model.parameters()).device
    return np.concatenate([torch.sigmoid(model(images[s:s + batch_size].to(device))).cpu().numpy()
                           for s in range(0, len(images), batch_size)])


def save_heatmap_png(rgb: np.ndarray, heat: np.ndarray, path: Path, title: str = "",
                     marks: list[np.ndarray] | None = None) -> Path:
    """RGB with the PullH, the PullV and the combined (larger of the two; the paper's Fig. 3 bottom) heatmaps
    overlaid side by side; ``marks``: per panel (PullH, PullV, combined), (N, 2) (row, col) pixels drawn as
    white crosses (the evaluated top-k)."""
    panels = list(heat) + [heat.max(axis=0)]
    fig, axes = plt.subplots(1, 1 + len(panels), figsize=(3 * (1 + len(panels)), 3.2))
    axes[0].imshow(rgb)
    axes[0].set_title(title or "RGB")
    for ax, h, name in zip(axes[1:], panels, PRIMITIVES + ("combined",)):
        ax.imshow(rgb)
        ax.imshow(h, cmap="jet", alpha=0.5, vmin=0, vmax=1)
        ax.set_title(name)
    for ax, m in zip(axes[1:], marks or []):
        if len(m):
            ax.scatter(np.asarray(m)[:, 1], np.asarray(m)[:, 0], marker="x", c="white", s=25, linewidths=1)
    for ax in axes:
        ax.axis("off")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    tmp.replace(path)
    return path


DEFINITIONS = {
    "top5_success": "headline, the combined heatmap (the paper's Fig. 3 bottom, the planner's pull bias): per "
                    "held-out view, the k best (pixel, primitive) pairs over both heatmaps on the object, each "
                    "pulled with its primitive; the success rate over all these pulls",
    "random_success": "the same with k uniformly random (object pixel, primitive) pairs per view (a random pull "
                      "action; object = movable and fixed links), same views, same run",
    "random_pixel_success": "k uniformly random object pixels per view, each pulled with the primitive the model "
                            "scores higher there: the baseline of the pixel choice alone",
    "per_primitive": "Where2Act's per-primitive protocol: per view and primitive, the k object pixels with the "
                     "highest actionability of that primitive vs k random object pixels, pulled with it; "
                     "per_primitive_mean pools both primitives (metrics.json's top5_success before 2026-12-17)",
    "pr_auc": "average precision of the predicted actionability at the held-out labelled interactions "
              "(all primitives pooled; per primitive under per_primitive)",
    "label_agreement": "fraction of re-executed stored held-out interactions whose outcome equals the stored label",
    "frames_with_success": "per primitive, fraction of views with at least one successful labelled interaction "
                           "(how often that primitive can succeed at all on a view)",
}


def top_pixels(heat: np.ndarray, on_object: np.ndarray, k: int) -> np.ndarray:
    """(<=k, 2) (row, col) of the ``k`` highest ``heat`` (H, W) pixels where ``on_object`` (H, W) is true,
    best first (ties by raster order)."""
    cand = np.argwhere(on_object)
    return cand[np.argsort(-heat[on_object], kind="stable")[:k]]


def top_pairs(heat: np.ndarray, on_object: np.ndarray, k: int) -> np.ndarray:
    """(<=k, 3) (primitive, row, col) of the ``k`` highest (pixel, primitive) pairs of ``heat`` (P, H, W) on
    the object, best first."""
    cand = np.argwhere(np.broadcast_to(on_object, heat.shape))
    return cand[np.argsort(-heat[:, on_object].reshape(-1), kind="stable")[:k]]


def _ratio(top: float | None, rand: float | None) -> float | None:
    """top / random; None (JSON null) when random never succeeded or either rate is undefined."""
    return float(top / rand) if top is not None and rand else None


def evaluate_affordance(model: ActionabilityUNet, dataset_dir: str | Path, out_dir: Path, rng: np.random.Generator,
                        k: int = 5, heatmap_frames: int = 4, progress: bool = True, check_labels: int = 8) -> dict:
    """Metrics of ``model`` on the held-out interaction dataset ``dataset_dir`` (see ``DEFINITIONS``); writes
    heatmap PNGs (chosen top-k pixels marked) and ``pulls.json`` (every executed pull) under ``out_dir``.
    ``check_labels``: stored interactions per view re-executed to check that execution reproduces the labels."""
    data = InteractionDataset(dataset_dir, model.config.image_size)
    job = job_from_dict(data.manifest["config"])
    heat = heatmaps(model, torch.stack([data.image(i) for i in range(len(data))]))
    labelled = heat[data.frame, data.primitive, data.pixel[:, 0], data.pixel[:, 1]]
    results = {"pr_auc": pr_auc(labelled, data.success), "labels": int(len(data.success)),
               "label_success_rate": float(np.mean(data.success)) if len(data.success) else None}
    top, rand = {p: [] for p in PRIMITIVES}, {p: [] for p in PRIMITIVES}
    best_top, best_rand, best_prims, pixel_rand, agree, pulls, f = [], [], [], [], [], [], 0
    objects = list(dict.fromkeys(fr["object_index"] for fr in data.frames))  # stored (shard) order
    pixel_rng = rng.spawn(1)[0]  # its own stream: the other baselines' draws are those of before it existed
    for i in tqdm(objects, desc="eval affordance", disable=not progress):
        for view in scene_views(job, i, Path(dataset_dir) / "objects", view_rng(job, i)):
            if not np.array_equal(view.rgb, data.rgb[f]) or not np.array_equal(view.mask, data.mask[f]):
                raise RuntimeError(f"{dataset_dir}: replayed view {f} differs from the stored one")

            def pull(kind: str, p: int, r: int, c: int) -> bool:
                res = view.pull(int(r), int(c), PRIMITIVES[p], job.pull)
                pulls.append({"frame": f, "object": view.world.desc.name, "kind": kind, "primitive": PRIMITIVES[p],
                              "pixel": [int(r), int(c)], "heat": float(heat[f, p, r, c]), "link": int(view.mask[r, c]),
                              "movable": bool(view.movable[r, c]), "success": res.success,
                              "joint_change": res.joint_change, "cosine": res.cosine})
                return res.success

            for n in np.flatnonzero(data.frame == f)[:check_labels]:
                agree.append(pull("label", int(data.primitive[n]), *data.pixel[n]) == bool(data.success[n]))
            on_object = view.mask >= 0
            cand = np.argwhere(on_object)
            marks = []
            for p, primitive in enumerate(PRIMITIVES):
                best = top_pixels(heat[f, p], on_object, k)
                marks.append(best)
                randoms = cand[rng.choice(len(cand), size=min(k, len(cand)), replace=False)]
                top[primitive] += [pull("primitive_top", p, r, c) for r, c in best]
                rand[primitive] += [pull("primitive_random", p, r, c) for r, c in randoms]
            pairs = np.argwhere(np.broadcast_to(on_object, heat[f].shape))
            best_pairs = top_pairs(heat[f], on_object, k)
            best_top += [pull("top", p, r, c) for p, r, c in best_pairs]
            marks.append(best_pairs[:, 1:])
            best_prims += [PRIMITIVES[p] for p, _, _ in best_pairs]
            best_rand += [pull("random", p, r, c)
                          for p, r, c in pairs[rng.choice(len(pairs), size=min(k, len(pairs)), replace=False)]]
            pix = cand[pixel_rng.choice(len(cand), size=min(k, len(cand)), replace=False)]
            preferred = heat[f][:, pix[:, 0], pix[:, 1]].argmax(axis=0)
            pixel_rand += [pull("random_pixel", p, r, c) for p, (r, c) in zip(preferred, pix)]
            if f < heatmap_frames:
                save_heatmap_png(view.rgb, heat[f], out_dir / f"heatmap_{f:03d}.png", view.world.desc.name[:24],
                                 marks=marks)
            f += 1
    def rates(tops: list[bool], randoms: list[bool]) -> dict:
        t, r = success_rate(tops), success_rate(randoms)
        return {"top5_success": t, "random_success": r, "ratio": _ratio(t, r)}

    results |= rates(best_top, best_rand) | {"top5_primitives": {p: best_prims.count(p) for p in PRIMITIVES}}
    results["random_pixel_success"] = success_rate(pixel_rand)
    results["pixel_ratio"] = _ratio(results["top5_success"], results["random_pixel_success"])
    results["per_primitive_mean"] = rates(sum(top.values(), []), sum(rand.values(), []))
    results["per_primitive"] = {}
    for j, p in enumerate(PRIMITIVES):
        sel = data.primitive == j
        results["per_primitive"][p] = rates(top[p], rand[p]) | {
            "pr_auc": pr_auc(labelled[sel], data.success[sel]),
            "label_success_rate": success_rate(list(data.success[sel])),
            "frames_with_success": len(set(data.frame[sel & data.success].tolist())) / max(len(data), 1)}
    results["label_agreement"] = success_rate(agree)
    results["executed"] = {"top5": len(best_top), "random": len(best_rand), "random_pixel": len(pixel_rand),
                           "primitive_top5": len(sum(top.values(), [])),
                           "primitive_random": len(sum(rand.values(), [])), "label_checks": len(agree),
                           "frames": f, "objects": len(objects)}
    results["k"] = k
    results["definitions"] = DEFINITIONS
    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = out_dir / ".pulls.json.tmp"
    tmp.write_text(strict_dumps(pulls))
    tmp.replace(out_dir / "pulls.json")
    return results
