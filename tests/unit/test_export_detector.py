"""pipeline.export_detector: the shipped checkpoint is float16 weights only, loads as a detector, and carries a
card with its source, metrics, sha256 and command."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf

from perception.detector.config import DetectorConfig

TINY = DetectorConfig(image_size=64, anchor_scale=4.0, fpn_channels=32, box_head_dim=64, mask_head_channels=32,
                      motion_hidden=64, rpn_batch_size=32, box_batch_size=32, in_channels=3)


@pytest.fixture
def trained(tmp_path) -> Path:
    from perception.checkpoint_io import save_atomic
    from perception.detector.model import PartDetector

    with torch.random.fork_rng():
        torch.manual_seed(0)
        model = PartDetector(TINY)
    optimizer = torch.optim.AdamW(model.parameters())
    return save_atomic({"kind": "detector", "model": model.state_dict(), "optimizer": optimizer.state_dict(),
                        "model_config": TINY.as_dict(), "step": 7, "camera": {"fovy_deg": 40.0},
                        "datasets": ["a", "b"]}, tmp_path / "run" / "checkpoints" / "step_0000007.pt")


def export(source: Path, out: Path, metrics: Path | None = None) -> dict:
    from pipeline.export_detector import run

    return run(OmegaConf.create({"checkpoint": str(source), "out": str(out),
                                 "metrics": None if metrics is None else str(metrics)}))


def test_export_is_half_precision_weights_that_load_as_the_same_detector(trained, tmp_path, monkeypatch):
    from perception.detector.checkpoint import load_checkpoint, load_detector

    monkeypatch.setattr(sys, "argv", ["export", f"checkpoint={trained}"])
    metrics = tmp_path / "metrics.json"
    metrics.write_text(json.dumps({"checkpoint": str(trained), "heldout": {"PDet": 0.5}, "dataset": "d",
                                   "real_set": {"object": "real_val", "ids": ["1"], "folders": ["/machine/1-abc"]}}))
    out = tmp_path / "ship" / "detector.pt"
    card = export(trained.parent.parent, out, metrics)  # a run folder: its latest step
    saved = torch.load(out, weights_only=True)
    assert "optimizer" not in saved and saved["step"] == 7 and saved["datasets"] == ["a", "b"]
    floats = [v for v in saved["model"].values() if v.is_floating_point()]
    assert floats and all(v.dtype == torch.float16 for v in floats)
    assert out.stat().st_size < 0.55 * trained.stat().st_size  # half the weight bytes (and no optimizer state)
    written = json.loads(out.with_suffix(".json").read_text())
    assert written == card and card["metrics"]["heldout"] == {"PDet": 0.5} and card["step"] == 7
    assert card["metrics"]["real_set"] == {"object": "real_val", "ids": ["1"]}  # not this machine's folders
    assert card["command"] == f"python -m pipeline.export_detector checkpoint={trained}" and len(card["sha256"]) == 64
    original, shipped = load_detector(trained), load_detector(out)
    for k, v in original.state_dict().items():
        w = shipped.state_dict()[k]
        assert w.dtype == v.dtype and torch.allclose(w, v, rtol=1e-3, atol=1e-4), k
    assert load_checkpoint(out)["camera"] == {"fovy_deg": 40.0}


def test_export_refuses_metrics_of_another_checkpoint(trained, tmp_path):
    from pipeline.validate import ConfigError

    metrics = tmp_path / "metrics.json"
    metrics.write_text(json.dumps({"checkpoint": "/elsewhere/step_0000001.pt"}))
    with pytest.raises(ConfigError, match="scores /elsewhere"):
        export(trained, tmp_path / "d.pt", metrics)
    with pytest.raises(ConfigError, match="no such file"):
        export(trained, tmp_path / "d.pt", tmp_path / "missing.json")
