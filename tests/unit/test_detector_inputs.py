"""Detector pieces without rendering: bad dataset dirs, origin encoding, config-driven errors."""
from __future__ import annotations

import json

import pytest
import torch

from perception.detector.dataset import DatasetError, ShardDataset, closest_point_on_line
from perception.detector.model import decode_origin, encode_origin


def test_dataset_dir_without_manifest_is_refused(tmp_path):
    with pytest.raises(DatasetError, match="no manifest.json there"):
        ShardDataset(tmp_path, 128)
    with pytest.raises(DatasetError, match="no such directory"):
        ShardDataset(tmp_path / "missing", 128)
    (tmp_path / "manifest.json").write_text(json.dumps({"shards": []}))
    with pytest.raises(DatasetError, match="no complete shard"):
        ShardDataset(tmp_path, 128)


def test_origin_encoding_round_trips():
    k = torch.tensor([[110.0, 0, 64], [0, 110.0, 64], [0, 0, 1]])
    boxes = torch.tensor([[10.0, 20, 50, 90], [0, 0, 128, 128]])
    origin = torch.tensor([[0.1, -0.2, 1.5], [-0.3, 0.05, 2.2]])
    assert torch.allclose(decode_origin(boxes, encode_origin(boxes, origin, k), k), origin, atol=1e-5)


def test_closest_point_on_line():
    import numpy as np

    p = closest_point_on_line(np.zeros(3), np.array([0.0, 2.0, 0.0]), np.array([1.0, 3.0, 0.0]))
    assert np.allclose(p, [0.0, 3.0, 0.0])


def test_unknown_backbone_and_norm_are_named():
    from perception.detector.config import DetectorConfig
    from perception.detector.model import PartDetector

    with pytest.raises(ValueError, match="model.backbone='vgg16'"):
        PartDetector(DetectorConfig(backbone="vgg16"))
    with pytest.raises(ValueError, match="model.norm='layer'"):
        PartDetector(DetectorConfig(norm="layer"))


def test_checkpoint_that_is_not_one(tmp_path):
    from perception.detector.checkpoint import CheckpointError, load_checkpoint

    bad = tmp_path / "step_0000001.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="not a readable torch checkpoint"):
        load_checkpoint(bad)
    torch.save({"weights": 1}, bad)
    with pytest.raises(CheckpointError, match="not a detector checkpoint"):
        load_checkpoint(bad)
