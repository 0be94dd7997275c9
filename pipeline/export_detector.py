"""Export a trained detector as the small checkpoint the main job ships: weights only, in float16.

    python -m pipeline.export_detector checkpoint=<run dir or step_XXXXXXX.pt> metrics=<eval metrics.json> \
      out=checkpoints/detector_r18_small.pt

Writes ``out`` (a ``detector`` checkpoint any stage reads: ``detector.checkpoint=<out>``; weights are cast
back to float32 on load) and ``<out>.json`` beside it: the source checkpoint, its training datasets and
step, the evaluation metrics (held-out and real, from eval_detector's ``metrics.json``), the file's sha256
and the command that made it. Float16 halves the file (13.4 M parameters: 27 MB instead of 54 MB, and the
optimizer state is dropped); detections change by rounding only.
"""
# No ``from __future__ import annotations``: Hydra reads the schema annotations at runtime.
import dataclasses
import hashlib
import json
import sys
from pathlib import Path
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

import pipeline  # noqa: F401  (registers ${repo_root:})
from pipeline.files import resolve_checkpoint, write_json_atomic
from pipeline.hydra_setup import stage_main
from pipeline.validate import ConfigError

KEPT = ("kind", "step", "model_config", "identity", "camera", "datasets")
"""Entries of a training checkpoint the export keeps (the optimizer, scheduler and RNG states are dropped)."""


@dataclasses.dataclass
class ExportDetectorSchema:
    paths: Any = MISSING
    checkpoint: str = MISSING
    metrics: Optional[str] = None  # eval_detector's metrics.json of this checkpoint (recorded beside the export)
    out: str = MISSING


ConfigStore.instance().store(name="export_detector_schema", node=ExportDetectorSchema)


def half_weights(state: dict) -> dict:
    """``state`` with its float32 tensors as float16 (integer buffers, e.g. counts, unchanged)."""
    import torch

    return {k: v.half() if torch.is_tensor(v) and v.dtype == torch.float32 else v for k, v in state.items()}


def card_metrics(metrics: dict) -> dict:
    """What of eval_detector's ``metrics.json`` the card keeps: the scores and the real set's ids (not the
    machine's folders of its real-size copies)."""
    kept = {k: metrics[k] for k in ("dataset", "heldout", "heldout_splits", "real") if k in metrics}
    if "real_set" in metrics:
        kept["real_set"] = {k: v for k, v in metrics["real_set"].items() if k != "folders"}
    return kept


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def run(cfg) -> dict:
    import torch

    from perception.checkpoint_io import save_atomic
    from perception.detector.checkpoint import load_checkpoint

    source = resolve_checkpoint(cfg.checkpoint, "detector", "checkpoint")
    metrics = None
    if cfg.metrics:
        path = Path(cfg.metrics)
        if not path.is_file():
            raise ConfigError(f"metrics={cfg.metrics}: no such file (eval_detector writes <run>/eval/.../metrics.json)")
        metrics = json.loads(path.read_text())
        if Path(metrics.get("checkpoint", "")).resolve() != source.resolve():
            raise ConfigError(f"metrics={cfg.metrics} scores {metrics.get('checkpoint')}, not {source}")
    ckpt = load_checkpoint(source)
    out = Path(cfg.out)
    if out.suffix != ".pt":
        raise ConfigError(f"out={cfg.out}: expected a .pt file")
    exported = {k: ckpt[k] for k in KEPT if k in ckpt} | {"model": half_weights(ckpt["model"])}
    save_atomic(exported, out)
    load_checkpoint(out)  # what was written reads back as a detector checkpoint
    card = {"file": out.name, "sha256": sha256(out), "bytes": out.stat().st_size, "source": str(source),
            "step": ckpt["step"], "datasets": ckpt.get("datasets"), "model_config": ckpt["model_config"],
            "dtype": str(torch.float16), "command": "python -m pipeline.export_detector " + " ".join(sys.argv[1:]),
            "metrics": None if metrics is None else card_metrics(metrics)}
    write_json_atomic(out.with_suffix(".json"), card, indent=1)
    print(f"wrote {out} ({card['bytes'] / 1e6:.1f} MB) and {out.with_suffix('.json')}")
    return card


main = stage_main("export_detector", run)


if __name__ == "__main__":
    main()
