"""Seeded, resumable detector training: AdamW, warm-up + cosine, checkpoints, TensorBoard, tqdm.

Randomness: weight init, Mask R-CNN's proposal sampling and the motion head's box jitter use torch's
global generator, so training runs inside ``torch.random.fork_rng`` seeded from ``TrainConfig.seed`` and
the generator state is saved in every checkpoint (the caller's global state is left untouched). The batch
order is a per-epoch permutation from ``numpy.random.default_rng([seed, epoch])``, a pure function of
the step, so a resumed run draws the same batches as an uninterrupted one. Several datasets train as one
``TrainingSet`` (their frames concatenated in order), so one dataset draws the same batches as before.
"""
from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path
from typing import Sequence

import numpy as np
import torch
from torch.utils.tensorboard import SummaryWriter
from torchvision.utils import draw_segmentation_masks
from tqdm import tqdm

from perception.checkpoint_io import CheckpointError, checkpoint_path, latest_checkpoint, resume_checkpoint, save_atomic
from perception.config_checks import strict_dumps
from perception.detector.checkpoint import KIND, checked_checkpoint, load_checkpoint, model_state
from perception.detector.config import DetectorConfig, TrainConfig
from perception.detector.dataset import ShardDataset, TrainingSet, collate, dataset_hash, mirror
from perception.detector.model import PartDetector


def batch_indices(seed: int, step: int, n: int, batch_size: int) -> np.ndarray:
    """Frame indices of the batch at ``step``: epoch-wise permutations of ``range(n)``, wrapped."""
    out = []
    for p in range(step * batch_size, (step + 1) * batch_size):
        epoch, k = divmod(p, n)
        out.append(np.random.default_rng([seed, epoch]).permutation(n)[k])
    return np.array(out)


def lr_factor(step: int, cfg: TrainConfig) -> float:
    if step < cfg.warmup_steps:
        return (step + 1) / cfg.warmup_steps
    t = (step - cfg.warmup_steps) / max(cfg.steps - cfg.warmup_steps, 1)
    return 0.05 + 0.95 * 0.5 * (1 + math.cos(math.pi * min(t, 1.0)))


def batch_samples(data: ShardDataset | TrainingSet, cfg: TrainConfig, step: int) -> list:
    """The samples of ``step``, each mirrored with probability ``cfg.mirror`` (a pure function of the step)."""
    samples = [data[int(i)] for i in batch_indices(cfg.seed, step, len(data), cfg.batch_size)]
    if cfg.mirror <= 0:
        return samples
    flips = np.random.default_rng([cfg.seed, step]).random(len(samples)) < cfg.mirror
    out = []
    for sample, flip in zip(samples, flips):
        if flip:
            image, target = mirror(sample.image, sample.target)
            sample = dataclasses.replace(sample, image=image, target=target)
        out.append(sample)
    return out


MOTION_LOSSES = ("loss_motion_type", "loss_axis", "loss_origin")


def loss_weight(name: str, cfg: TrainConfig) -> float:
    """Weight of the loss term ``name`` in the training objective."""
    if name in MOTION_LOSSES:
        return cfg.motion_weight
    return cfg.semantic_weight if name in ("loss_semantic", "loss_boundary") else 1.0


def _to(device: str, targets: list[dict]) -> list[dict]:
    return [{k: v.to(device) for k, v in t.items()} for t in targets]


@torch.no_grad()
def _sample_image(model: PartDetector, image: torch.Tensor, device: str) -> torch.Tensor:
    """(3, H, W) uint8: the RGB with the detections scoring > 0.5 drawn as masks."""
    was_training = model.training
    model.eval()
    det = model(image[None].to(device))[0]
    model.train(was_training)
    rgb = (image[:3] * 255).to(torch.uint8).cpu()
    keep = det["scores"] > 0.5
    masks = det["masks"][keep, 0].cpu() > 0.5
    return draw_segmentation_masks(rgb, masks, alpha=0.5) if len(masks) else rgb


def train_detector(dataset_dir: str | Path | Sequence[str | Path], out_dir: str | Path,
                   model_cfg: DetectorConfig = DetectorConfig(), cfg: TrainConfig = TrainConfig(),
                   device: str = "cpu", progress: bool = True) -> dict:
    """Train (or resume from the latest checkpoint in ``out_dir``) up to ``cfg.steps``.

    dataset_dir: a render-stage directory, or a list of them trained on as one set (``TrainingSet``); the
    checkpoints record them (``datasets``) and their config hashes (``identity``, which a resumed run must match).
    Returns ``{"step", "losses": {step: total loss} of the steps run in this call, "seconds", "checkpoint"}``.
    """
    out_dir = Path(out_dir)
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise ValueError(f"device={device!r} but torch sees no CUDA device; use device=cpu")
    data = TrainingSet(dataset_dir, model_cfg.image_size, model_cfg.in_channels, model_cfg.depth_scale,
                       cfg.min_pixels)
    # What a resumed run must share with the checkpoint (logging cadence may change between runs); one
    # dataset's hash stays a string (as checkpoints written before dataset lists).
    schedule = {k: v for k, v in dataclasses.asdict(cfg).items() if k not in ("checkpoint_every", "log_every", "image_every")}
    identity = {"train": schedule, "dataset_hash": dataset_hash(data.manifests)}
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(cfg.seed)
        model = PartDetector(model_cfg).to(device).train()
        model.type_counts.copy_(data.type_counts())
        # fused: one kernel over all parameters, the same update several times faster on CPU (docs/results.md)
        optimizer = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, fused=True)
        scheduler = torch.optim.lr_scheduler.LambdaLR(optimizer, lambda s: lr_factor(s, cfg))
        start = 0
        if cfg.init_from:
            source = Path(cfg.init_from)
            source = latest_checkpoint(source) or source if source.is_dir() else source
            model.load_state_dict(model_state(load_checkpoint(source, model_cfg, device), model))
            model.type_counts.copy_(data.type_counts())
        resume, ckpt = resume_checkpoint(out_dir, KIND, device)
        if resume is not None:
            ckpt = checked_checkpoint(ckpt, model_cfg, resume)
            if ckpt["identity"].get("train") == schedule and ckpt["identity"] != identity:
                raise CheckpointError(f"{resume}: trained on other datasets ({ckpt.get('datasets', 'not recorded')}, "
                                      f"config hashes {ckpt['identity']['dataset_hash']}) than dataset="
                                      f"{[str(r) for r in data.roots]} (hashes {identity['dataset_hash']}); give the "
                                      "same list, or use another out_dir")
            if ckpt["identity"] != identity:
                raise CheckpointError(f"{resume}: written for another training config or dataset "
                                      f"({ckpt['identity']} vs {identity}); use another out_dir")
            model.load_state_dict(model_state(ckpt, model))
            optimizer.load_state_dict(ckpt["optimizer"])
            scheduler.load_state_dict(ckpt["scheduler"])
            torch.set_rng_state(ckpt["torch_rng"])
            start = ckpt["step"]
        # A crashed run's events after the checkpoint are dropped; the checkpoint's own step was logged before it.
        writer = SummaryWriter(str(out_dir / "tensorboard"), purge_step=start + 1)
        losses, t0, last = {}, time.perf_counter(), resume
        bar = tqdm(range(start, cfg.steps), initial=start, total=cfg.steps, desc="train detector", disable=not progress)
        for step in bar:
            images, targets = collate(batch_samples(data, cfg, step))
            parts = model(images.to(device), _to(device, targets))
            loss = sum(v * loss_weight(k, cfg) for k, v in parts.items())
            if not torch.isfinite(loss):
                raise FloatingPointError(f"step {step + 1}: loss is {loss.item()} ({ {k: v.item() for k, v in parts.items()} })")
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            if cfg.grad_clip > 0:
                torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
            optimizer.step()
            scheduler.step()
            done = step + 1
            losses[done] = float(loss.item())
            bar.set_postfix(loss=f"{losses[done]:.3f}")
            if done % cfg.log_every == 0 or done == cfg.steps:
                writer.add_scalar("loss/total", losses[done], done)
                for k, v in parts.items():
                    writer.add_scalar(f"loss/{k}", float(v.item()), done)
                writer.add_scalar("lr", optimizer.param_groups[0]["lr"], done)
            if cfg.image_every and (done % cfg.image_every == 0 or done == cfg.steps):
                writer.add_image("predictions", _sample_image(model, data.image(0), device), done)
            if done % cfg.checkpoint_every == 0 or done == cfg.steps:
                last = save_atomic({"kind": KIND, "model": model.state_dict(), "optimizer": optimizer.state_dict(),
                                    "scheduler": scheduler.state_dict(), "torch_rng": torch.get_rng_state(),
                                    "step": done, "model_config": model_cfg.as_dict(), "identity": identity,
                                    "camera": data.camera, "datasets": [str(r) for r in data.roots]},
                                   checkpoint_path(out_dir, done))
        writer.close()
    seconds = time.perf_counter() - t0
    summary = {"step": max([start, *losses]), "losses": losses, "seconds": seconds,
               "checkpoint": str(last) if last else None}
    (out_dir / "train_summary.json").write_text(strict_dumps(summary | {"losses": list(losses.items())[-20:]}))
    return summary

