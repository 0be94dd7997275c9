"""Train the actionability U-Net with per-pixel binary cross-entropy on collected pull labels.

Supervision per frame and primitive: the simulated pixels with their labels, and every pixel off a movable
link (fixed links of the object, background) as a free negative (a pull there fails by the label's first
rule). With ``balanced`` (the default) the loss per frame and primitive is the weighted mean BCE of the
labelled pixels + ``negative_weight`` x the mean BCE over the object's fixed-link pixels +
``background_weight`` x the mean over the background, so the few labels are not drowned by ~16k free
negatives; without it every free negative has the per-pixel weight ``negative_weight`` (and the background
the same) against 1 per label. Seeded and resumable as the detector's trainer: the batch order
is a pure function of the step, torch's global generator runs inside ``fork_rng`` and is checkpointed.
"""
from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import torch
import torch.nn.functional as F
from torch.utils.tensorboard import SummaryWriter
from tqdm import tqdm

from perception.affordance.model import ActionabilityUNet, UNetConfig
from perception.checkpoint_io import CheckpointError, checkpoint_path, read_checkpoint, resume_checkpoint, save_atomic
from perception.config_checks import check_at_least, check_positive
from perception.detector.dataset import DatasetError, check_compatible, dataset_hash
from perception.detector.train import batch_indices

KIND = "affordance"
"""``kind`` of an actionability checkpoint (``perception.checkpoint_io``)."""
COLLECT_COMMAND = "pipeline.collect_interactions"
"""The stage that writes interaction datasets (named in a bad dataset's error)."""


@dataclass(frozen=True)
class AffordanceTrainConfig:
    steps: int = 1500
    """Optimizer steps."""
    batch_size: int = 8
    lr: float = 2.0e-3
    """AdamW peak learning rate."""
    cosine: bool = True
    """Decay the learning rate to 0 over ``steps`` with a half cosine (else constant)."""
    flip: bool = True
    """Mirror each training image left-right with probability 1/2 (a mirrored scene is a valid scene: the
    pull directions come from the mirrored normals, PullV is unchanged); a pure function of seed, step, slot."""
    weight_decay: float = 1.0e-4
    negative_weight: float = 1.5
    """Weight of the free negatives on the object's fixed links (balanced: of their mean BCE against the
    labels' mean; else per pixel, background included)."""
    background_weight: float = 0.1
    """balanced only: weight of the mean BCE over background pixels (never evaluated or planned on)."""
    balanced: bool = True
    """Per-term means (see the module doc) instead of per-pixel weights."""
    positive_weight: float = 3.0
    """Extra weight of successful pulls among the labels."""
    checkpoint_every: int = 250
    log_every: int = 25
    seed: int = 0

    def __post_init__(self) -> None:
        check_at_least(self, 1, "steps", "batch_size", "checkpoint_every", "log_every")
        check_at_least(self, 0, "seed")
        check_positive(self, "lr")


class InteractionDataset:
    """Frames and labels of one or more interaction datasets (``perception.affordance.collect``), in memory.

    Several roots are one set, concatenated in the given order (frame indices offset per root); they must
    share the camera's optics. ``manifest`` is the first root's, ``manifests`` all of them."""

    def __init__(self, root: str | Path | Sequence[str | Path], image_size: int):
        roots = [Path(root)] if isinstance(root, (str, Path)) else [Path(r) for r in root]
        self.manifests = check_compatible(roots, COLLECT_COMMAND)
        self.root, self.manifest = roots[0], self.manifests[0]
        parts = {k: [] for k in ("rgb", "depth", "mask", "movable", "frame", "pixel", "primitive", "success")}
        offset = 0
        self.frames: list[dict] = []
        for r, manifest in zip(roots, self.manifests):
            for shard in manifest["shards"]:
                folder = r / shard["path"]
                with np.load(folder / "frames.npz") as data:
                    for k in parts:  # ``bool + 0`` would promote the masks and labels to int64 (``~`` then is -1/-2)
                        parts[k].append(data[k] + offset if k == "frame" else data[k])
                self.frames += json.loads((folder / "frames.json").read_text())["frames"]
                offset = len(self.frames)
        for k, v in parts.items():
            setattr(self, k, np.concatenate(v))
        for k in ("movable", "success"):
            if getattr(self, k).dtype != bool:
                raise DatasetError(f"dataset={self.root}: {k} is {getattr(self, k).dtype}, expected bool")
        if self.rgb.shape[1:3] != (image_size, image_size):
            raise DatasetError(f"dataset={self.root}: images are {self.rgb.shape[1]}x{self.rgb.shape[2]}, the "
                               f"affordance model expects {image_size}x{image_size} (model.image_size)")

    def __len__(self) -> int:
        return len(self.rgb)

    def image(self, i: int) -> torch.Tensor:
        """(4, H, W) float32: RGB in [0, 1], depth in metres."""
        rgb = torch.from_numpy(self.rgb[i]).permute(2, 0, 1).float() / 255.0
        return torch.cat([rgb, torch.from_numpy(self.depth[i]).float()[None]])

    def labels(self, i: int, negative_weight: float, positive_weight: float,
               background_weight: float | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(2, H, W) targets and weights of frame ``i``. With ``background_weight`` None, per-pixel weights:
        ``negative_weight`` off movable links, ``positive_weight`` / 1 on successful / failed labels; else
        balanced: per primitive the label weights sum to 1, the fixed-link pixels' to ``negative_weight``
        and the background's to ``background_weight`` (a frame's loss is a weighted sum of three means)."""
        h, w = self.mask.shape[1:]
        target = torch.zeros(2, h, w)
        if background_weight is None:
            off = torch.from_numpy(np.logical_not(self.movable[i])).float()
            weight = off.expand(2, h, w).clone() * negative_weight
        else:
            fixed = torch.from_numpy((self.mask[i] >= 0) & np.logical_not(self.movable[i])).float()
            background = torch.from_numpy(self.mask[i] < 0).float()
            plane = (fixed * negative_weight / max(float(fixed.sum()), 1.0)
                     + background * background_weight / max(float(background.sum()), 1.0))
            weight = plane.expand(2, h, w).clone()
        sel = self.frame == i
        for (r, c), p, s in zip(self.pixel[sel], self.primitive[sel], self.success[sel]):
            target[p, r, c] = float(s)
            weight[p, r, c] = positive_weight if s else 1.0
        if background_weight is not None:
            for p in range(2):
                on = np.zeros((h, w), bool)
                on[tuple(self.pixel[sel & (self.primitive == p)].T)] = True
                if on.any():
                    labelled = torch.from_numpy(on)
                    weight[p][labelled] /= float(weight[p][labelled].sum())
        return target, weight


def train_affordance(dataset_dir: str | Path | Sequence[str | Path], out_dir: str | Path,
                     model_cfg: UNetConfig = UNetConfig(), cfg: AffordanceTrainConfig = AffordanceTrainConfig(),
                     device: str = "cpu", progress: bool = True) -> dict:
    """Train (or resume) up to ``cfg.steps``; returns ``{"step", "losses", "seconds", "checkpoint"}``."""
    out_dir = Path(out_dir)
    data = InteractionDataset(dataset_dir, model_cfg.image_size)
    schedule = {k: v for k, v in dataclasses.asdict(cfg).items() if k not in ("checkpoint_every", "log_every")}
    identity = {"train": schedule, "dataset_hash": dataset_hash(data.manifests)}
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(cfg.seed)
        model = ActionabilityUNet(model_cfg).to(device).train()
        optimizer = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
        start = 0
        last, ckpt = resume_checkpoint(out_dir, KIND, device)
        if last is not None:
            if ckpt["model_config"] != model_cfg.as_dict() or ckpt.get("identity") != identity:
                raise CheckpointError(f"{last}: written for another model/training config or dataset; use another out_dir")
            model.load_state_dict(ckpt["model"])
            optimizer.load_state_dict(ckpt["optimizer"])
            torch.set_rng_state(ckpt["torch_rng"])
            start = ckpt["step"]
        # A crashed run's events after the checkpoint are dropped; the checkpoint's own step was logged before it.
        writer = SummaryWriter(str(out_dir / "tensorboard"), purge_step=start + 1)
        losses, t0 = {}, time.perf_counter()
        for step in tqdm(range(start, cfg.steps), initial=start, total=cfg.steps, desc="train affordance",
                         disable=not progress):
            idx = batch_indices(cfg.seed, step, len(data), cfg.batch_size)
            images = torch.stack([data.image(int(i)) for i in idx])
            tw = [data.labels(int(i), cfg.negative_weight, cfg.positive_weight,
                              cfg.background_weight if cfg.balanced else None) for i in idx]
            target = torch.stack([t for t, _ in tw])
            weight = torch.stack([w for _, w in tw])
            if cfg.flip:
                mirror = torch.from_numpy(np.random.default_rng([cfg.seed, step, 1]).random(len(idx)) < 0.5)
                images, target, weight = (torch.where(mirror[:, None, None, None], x.flip(-1), x)
                                          for x in (images, target, weight))
            images, target, weight = images.to(device), target.to(device), weight.to(device)
            for group in optimizer.param_groups:
                # a Python float: a numpy one would make the checkpoint unloadable with weights_only
                group["lr"] = float(cfg.lr * (0.5 * (1.0 + np.cos(np.pi * step / cfg.steps)) if cfg.cosine else 1.0))
            logits = model(images)
            loss = (F.binary_cross_entropy_with_logits(logits, target, reduction="none") * weight).sum() / weight.sum()
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            done = step + 1
            losses[done] = float(loss.item())
            if done % cfg.log_every == 0 or done == cfg.steps:
                writer.add_scalar("loss/bce", losses[done], done)
                writer.add_scalar("lr", optimizer.param_groups[0]["lr"], done)
            if done % cfg.checkpoint_every == 0 or done == cfg.steps:
                last = save_atomic({"kind": KIND, "model": model.state_dict(), "optimizer": optimizer.state_dict(),
                                    "torch_rng": torch.get_rng_state(), "step": done,
                                    "model_config": model_cfg.as_dict(), "identity": identity},
                                   checkpoint_path(out_dir, done))
        writer.close()
    return {"step": max([start, *losses]), "losses": losses, "seconds": time.perf_counter() - t0,
            "checkpoint": str(last) if last else None}


def load_affordance(path: str | Path, expected: UNetConfig | None = None, device: str = "cpu") -> ActionabilityUNet:
    """The U-Net of a checkpoint in eval mode; with ``expected`` the checkpoint must match that config."""
    ckpt = read_checkpoint(path, KIND, device)
    saved = ckpt["model_config"]
    if set(saved) != set(UNetConfig.__dataclass_fields__):
        raise CheckpointError(f"{path}: not an affordance checkpoint (model_config {saved})")
    if expected is not None and saved != expected.as_dict():
        diff = [f"model.{k}: checkpoint {saved[k]!r}, requested {v!r}" for k, v in expected.as_dict().items() if saved[k] != v]
        raise CheckpointError(f"{path} was written for another model config: " + "; ".join(diff))
    model = ActionabilityUNet(UNetConfig(**saved)).to(device)
    model.load_state_dict(ckpt["model"])
    return model.eval()
