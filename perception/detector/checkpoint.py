"""Detector checkpoints that remember the model config they belong to (files: ``perception.checkpoint_io``)."""
from __future__ import annotations

import re
from pathlib import Path

from perception.checkpoint_io import CheckpointError, read_checkpoint
from perception.detector.config import DetectorConfig
from perception.detector.model import PartDetector

KIND = "detector"
"""``kind`` of a detector checkpoint (``perception.checkpoint_io``)."""

ADDED_FIELDS = {"head_norm": False, "semantic_head": False, "boundary_head": False, "nms_iou": 0.3,
                "rpn_pre_nms_train": 1000, "roi_sampling_ratio": 2, "flip_tta": True}
"""Model config fields added after the first checkpoints were written, with the values those checkpoints
were trained with (a checkpoint that lacks a field gets this value, not today's default). ``nms_iou`` and
``flip_tta`` are inference only (training never reads them): such checkpoints run with today's values."""


def step_of(path: Path) -> int:
    match = re.fullmatch(r"step_(\d+)\.pt", Path(path).name)
    if not match:
        raise CheckpointError(f"{path}: not a detector checkpoint name (step_XXXXXXX.pt)")
    return int(match.group(1))


def check_model_config(saved: dict, expected: DetectorConfig, path: Path) -> None:
    """Raise ``CheckpointError`` naming each field where ``saved`` differs from ``expected``."""
    want = expected.as_dict()
    diff = [f"model.{k}: checkpoint {saved.get(k)!r}, requested {v!r}" for k, v in want.items() if saved.get(k) != v]
    diff += [f"model.{k}: checkpoint {saved[k]!r}, requested (none)" for k in saved if k not in want]
    if diff:
        raise CheckpointError(f"{path} was written for another model config: " + "; ".join(diff))


def checked_checkpoint(ckpt: dict, expected: DetectorConfig | None, path: Path) -> dict:
    """``ckpt`` (read from ``path``) with ``ADDED_FIELDS`` filled in; with ``expected``, it must have been
    written for exactly that model config."""
    ckpt["model_config"] = ADDED_FIELDS | ckpt["model_config"]
    if expected is not None:
        check_model_config(ckpt["model_config"], expected, path)
    return ckpt


def load_checkpoint(path: str | Path, expected: DetectorConfig | None = None, device: str = "cpu") -> dict:
    """The checkpoint dict (``model``, ``optimizer``, ``step``, ``model_config`` ...); with ``expected``, it
    must have been written for exactly that model config."""
    return checked_checkpoint(read_checkpoint(path, KIND, device), expected, Path(path))


def load_detector(path: str | Path, expected: DetectorConfig | None = None, device: str = "cpu") -> PartDetector:
    """A ``PartDetector`` in eval mode with the checkpoint's weights (and the checkpoint's config)."""
    return detector_from(load_checkpoint(path, expected, device), path, device)


def model_state(ckpt: dict, model: PartDetector) -> dict:
    """The checkpoint's weights for ``model``; a checkpoint from before ``type_counts`` keeps the model's
    (zeros: the motion head's types alone; in a training run, the training set's counts)."""
    state = ckpt["model"]
    return state if "type_counts" in state else state | {"type_counts": model.type_counts}


def detector_from(ckpt: dict, path: str | Path, device: str = "cpu") -> PartDetector:
    """``load_detector`` of an already loaded checkpoint dict (``path`` names it in errors): callers that
    also need the checkpoint's step or camera read the file once."""
    saved = ckpt["model_config"]
    known = set(DetectorConfig.__dataclass_fields__)
    if set(saved) - known:
        raise CheckpointError(f"{path}: unknown model config fields {sorted(set(saved) - known)}")
    model = PartDetector(DetectorConfig(**saved)).to(device)
    model.load_state_dict(model_state(ckpt, model))
    return model.eval()


def training_camera(ckpt: dict) -> dict | None:
    """The render camera (``CameraConfig`` fields) of the dataset a checkpoint was trained on, or None for a
    checkpoint written before cameras were recorded. Beliefs should view objects through the same camera."""
    return ckpt.get("camera")
