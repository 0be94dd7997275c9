"""Checkpoint files that cannot run code when loaded, written atomically, with one error for a bad file.

A checkpoint is a dict of tensors and plain metadata (dict, list, tuple, str, int, float, bool, None) with
``kind`` naming the model it belongs to; ``torch.load(weights_only=True)`` reads exactly these types, so a
crafted pickle is refused instead of executed. ``save_atomic`` refuses anything else, so each writer
converts (dataclass configs to dicts, numpy values to Python numbers or tensors, paths to strings).
"""
from __future__ import annotations

import logging
import os
import re
from collections import OrderedDict
from pathlib import Path

import numpy as np
import torch

log = logging.getLogger(__name__)

PLAIN_TYPES = (str, int, float, bool, type(None))

LEGACY_NUMPY = [np._core.multiarray.scalar, (np._core.multiarray.scalar, "numpy.core.multiarray.scalar"),
                np.dtype, np.dtypes.Float64DType]
"""The only globals a checkpoint may hold beyond torch's: numpy float64 scalars (an affordance optimizer's
learning rate in files written before ``kind``; numpy 1 names them ``numpy.core``). They rebuild a number
from a dtype and raw bytes and call nothing else."""

LEGACY_KIND_FIELDS = {"detector": "backbone", "affordance": "base_channels"}
"""Files written before ``kind`` are told apart by a ``model_config`` field that only that model has."""


class CheckpointError(ValueError):
    """A checkpoint file that is missing, unreadable, of another kind or for another config (the message
    names the file and what is wrong)."""


def plain_problem(obj, where: str = "checkpoint") -> str | None:
    """Where ``obj`` holds a value that ``torch.load(weights_only=True)`` would refuse (and its type), or None.
    Exact types: a numpy float64 is a ``float`` subclass but pickles as a numpy scalar."""
    if isinstance(obj, torch.Tensor) or type(obj) in PLAIN_TYPES:
        return None
    if type(obj) in (dict, OrderedDict):
        for k, v in obj.items():
            if type(k) not in (str, int):
                return f"{where} has a key {k!r} of type {type(k).__module__}.{type(k).__qualname__}"
            if problem := plain_problem(v, f"{where}[{k!r}]"):
                return problem
        return None
    if type(obj) in (list, tuple):
        return next((p for i, v in enumerate(obj) if (p := plain_problem(v, f"{where}[{i}]"))), None)
    return f"{where} is a {type(obj).__module__}.{type(obj).__qualname__}"


def save_atomic(obj: dict, path: Path) -> Path:
    """``torch.save`` of a plain checkpoint dict to a temporary name, then rename (a kill leaves the old
    file or the new one). Raises ``TypeError`` naming a value that would not load with weights_only."""
    problem = plain_problem(obj)
    if problem:
        raise TypeError(f"{path}: {problem}; a checkpoint holds tensors and plain Python values only")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    torch.save(obj, tmp)
    os.replace(tmp, path)
    return path


def kind_of(ckpt: dict) -> str | None:
    """The model kind a checkpoint dict belongs to (``kind``, or for older files a telling config field)."""
    if isinstance(ckpt.get("kind"), str):
        return ckpt["kind"]
    config = ckpt.get("model_config")
    found = [k for k, field in LEGACY_KIND_FIELDS.items() if isinstance(config, dict) and field in config]
    return found[0] if len(found) == 1 else None


def _reason(e: Exception) -> str:
    """One line of why ``torch.load`` refused a file (its weights-only errors run to a page of advice)."""
    unsafe = re.search(r"GLOBAL (\S+)", str(e))
    if unsafe:
        return f"it would call {unsafe.group(1)}, which a checkpoint never does: refused, nothing was run"
    advice = ("Weights only load failed", "Please file an issue", "Check the documentation", "WeightsUnpickler error")
    lines = [line.strip() for line in str(e).splitlines() if line.strip() and not line.startswith(advice)]
    return f"{type(e).__name__}: {lines[0][:200] if lines else 'no message'}"


def read_checkpoint(path: str | Path, kind: str, device: str = "cpu") -> dict:
    """The checkpoint dict at ``path``, loaded with ``weights_only=True``; it must be a ``kind`` checkpoint
    with ``model`` weights and a ``model_config`` dict."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint={path}: no such file")
    try:
        with torch.serialization.safe_globals(LEGACY_NUMPY):
            ckpt = torch.load(path, map_location=device, weights_only=True)
    except Exception as e:  # noqa: BLE001 - torch raises many types for a bad file
        raise CheckpointError(f"{path}: not a readable torch checkpoint ({_reason(e)})") from e
    if not isinstance(ckpt, dict) or not isinstance(ckpt.get("model_config"), dict) or "model" not in ckpt:
        raise CheckpointError(f"{path}: not a {kind} checkpoint (no model_config / model entries)")
    found = kind_of(ckpt)
    if found != kind:
        raise CheckpointError(f"{path}: a checkpoint of kind {found or 'unknown'!r}, expected {kind!r}")
    return ckpt


def checkpoint_path(out_dir: Path, step: int) -> Path:
    return Path(out_dir) / "checkpoints" / f"step_{step:07d}.pt"


def checkpoints(out_dir: Path) -> list[Path]:
    """The checkpoints under ``out_dir/checkpoints``, lowest step first."""
    folder = Path(out_dir) / "checkpoints"
    return sorted(folder.glob("step_*.pt")) if folder.is_dir() else []


def latest_checkpoint(out_dir: Path) -> Path | None:
    """The checkpoint with the highest step under ``out_dir/checkpoints``, or None."""
    found = checkpoints(out_dir)
    return found[-1] if found else None


def resume_checkpoint(out_dir: Path, kind: str, device: str = "cpu") -> tuple[Path | None, dict | None]:
    """The newest checkpoint under ``out_dir`` that loads, and its dict, or (None, None). A damaged newer
    one (a disk filled up, a copy cut short) is skipped with a warning: training repeats its steps."""
    for path in reversed(checkpoints(out_dir)):
        try:
            return path, read_checkpoint(path, kind, device)
        except CheckpointError as e:
            log.warning("skipping %s to resume from an older checkpoint: %s", path.name, e)
    return None, None
