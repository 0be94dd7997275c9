"""Shared command line of the benchmarks that score a trained detector on held-out splits."""
from __future__ import annotations

import argparse

import torch

from perception.detector.checkpoint import load_detector
from perception.detector.dataset import ShardDataset
from perception.detector.model import PartDetector

SPLITS = "data/render/det_heldout,data/render/det_val,data/render/det_test"
"""The three reported held-out splits (object seeds from 100000, 200000, 300000)."""


def parser(description: str) -> argparse.ArgumentParser:
    """``--checkpoint``, ``--datasets`` (comma-separated, pooled) and ``--threads``."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--datasets", default=SPLITS, help="comma-separated held-out splits, pooled")
    ap.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    return ap


def model_and_data(args: argparse.Namespace) -> tuple[PartDetector, list[ShardDataset]]:
    """The checkpoint's detector (``args.threads`` torch threads) and the splits, loaded for its config."""
    torch.set_num_threads(args.threads)
    model = load_detector(args.checkpoint)
    mc = model.config
    return model, [ShardDataset(path, mc.image_size, mc.in_channels, mc.depth_scale) for path in args.datasets.split(",")]
