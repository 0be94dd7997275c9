"""Shared command line of the benchmarks that score a trained detector on held-out splits."""
from __future__ import annotations

import argparse

import torch

from perception.detector.checkpoint import load_detector
from perception.detector.config import DetectorConfig
from perception.detector.dataset import ShardDataset
from perception.detector.model import PartDetector

SPLITS = "data/render/det_heldout,data/render/det_val,data/render/det_test"
"""The three reported held-out splits (object seeds from 100000, 200000, 300000)."""


def parser(description: str, datasets: str = SPLITS, checkpoint_required: bool = True) -> argparse.ArgumentParser:
    """``--checkpoint``, ``--datasets`` (comma-separated, pooled) and ``--threads``."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--checkpoint", required=checkpoint_required)
    ap.add_argument("--datasets", default=datasets, help="comma-separated splits, pooled")
    ap.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    return ap


def load_splits(datasets: str, config: DetectorConfig) -> list[ShardDataset]:
    """The comma-separated ``datasets``, loaded for a detector of ``config``."""
    return [ShardDataset(path, config.image_size, config.in_channels, config.depth_scale)
            for path in datasets.split(",")]


def model_and_data(args: argparse.Namespace) -> tuple[PartDetector, list[ShardDataset]]:
    """The checkpoint's detector (``args.threads`` torch threads) and the splits, loaded for its config."""
    torch.set_num_threads(args.threads)
    model = load_detector(args.checkpoint)
    return model, load_splits(args.datasets, model.config)
