"""Checkpoint files never run code when loaded; a damaged file or one of the other model is a named
``CheckpointError`` for both the detector's and the affordance model's loaders."""
from __future__ import annotations

import os
import pickle

import numpy as np
import pytest
import torch

from perception.affordance.model import ActionabilityUNet, UNetConfig
from perception.affordance.train import load_affordance
from perception.checkpoint_io import CheckpointError, save_atomic
from perception.detector.checkpoint import load_checkpoint
from perception.detector.config import DetectorConfig

TINY_UNET = UNetConfig(base_channels=4, levels=2, image_size=16)
LOADERS = {"detector": load_checkpoint, "affordance": load_affordance}


class WritesMarker:
    """Unpickling this calls ``os.system`` (as a crafted checkpoint would)."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return os.system, (f"touch {self.marker}",)


def _affordance_checkpoint(path, **extra):
    model = ActionabilityUNet(TINY_UNET)
    return save_atomic({"kind": "affordance", "model": model.state_dict(), "model_config": TINY_UNET.as_dict(),
                        "step": 1} | extra, path)


@pytest.mark.parametrize("kind", sorted(LOADERS))
@pytest.mark.parametrize("writer", ["torch_save", "raw_pickle"])
def test_crafted_pickle_is_refused_and_never_runs(tmp_path, kind, writer):
    """Regression: ``torch.load(weights_only=False)`` ran the file's command before saying it was not a
    checkpoint."""
    marker, path = tmp_path / "marker", tmp_path / "step_0000001.pt"
    payload = {"kind": kind, "model": WritesMarker(marker), "model_config": {}}
    if writer == "torch_save":
        torch.save(payload, path)
    else:
        path.write_bytes(pickle.dumps(payload, protocol=2))
    with pytest.raises(CheckpointError, match="it would call .*system.*nothing was run") as info:
        LOADERS[kind](path)
    assert str(path) in str(info.value)
    assert not marker.exists(), "loading ran the pickle's command"


@pytest.mark.parametrize("kind", sorted(LOADERS))
def test_random_bytes_are_a_checkpoint_error(tmp_path, kind):
    """Regression: the affordance loader raised pickle's raw ``OverflowError`` for random bytes."""
    path = tmp_path / "step_0000001.pt"
    path.write_bytes(np.random.default_rng(0).bytes(4096))
    with pytest.raises(CheckpointError, match=f"{path}: not a readable torch checkpoint"):
        LOADERS[kind](path)


def test_a_checkpoint_of_the_other_model_is_named(tmp_path):
    affordance = _affordance_checkpoint(tmp_path / "affordance.pt")
    with pytest.raises(CheckpointError, match="a checkpoint of kind 'affordance', expected 'detector'"):
        load_checkpoint(affordance)
    detector = save_atomic({"model": {}, "model_config": DetectorConfig().as_dict(), "step": 0}, tmp_path / "det.pt")
    with pytest.raises(CheckpointError, match="a checkpoint of kind 'detector', expected 'affordance'"):
        load_affordance(detector)


def test_checkpoints_of_the_old_writers_still_load(tmp_path):
    """Files written before ``kind``: the affordance trainer stored its learning rate as a numpy float64
    (loaded through the documented allow-list); a detector's had only tensors and plain values."""
    model = ActionabilityUNet(TINY_UNET)
    optimizer = torch.optim.AdamW(model.parameters())
    optimizer.param_groups[0]["lr"] = np.float64(1e-3)
    old = tmp_path / "old_affordance.pt"
    torch.save({"model": model.state_dict(), "optimizer": optimizer.state_dict(), "torch_rng": torch.get_rng_state(),
                "step": 1, "model_config": TINY_UNET.as_dict()}, old)
    loaded = load_affordance(old)
    assert all(torch.equal(a, b) for a, b in zip(loaded.state_dict().values(), model.state_dict().values()))
    old_detector = tmp_path / "old_detector.pt"
    torch.save({"model": {}, "model_config": {"backbone": "resnet18"}, "step": 0}, old_detector)
    assert load_checkpoint(old_detector)["model_config"]["backbone"] == "resnet18"


def test_save_refuses_what_would_not_load(tmp_path):
    with pytest.raises(TypeError, match=r"checkpoint\['optimizer'\]\['lr'\] is a numpy.float64"):
        save_atomic({"optimizer": {"lr": np.float64(0.1)}}, tmp_path / "x.pt")
    with pytest.raises(TypeError, match=r"checkpoint\['out'\] is a pathlib"):
        save_atomic({"out": tmp_path}, tmp_path / "x.pt")
    assert not list(tmp_path.iterdir()), "nothing is written"
