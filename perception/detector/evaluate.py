"""Evaluate a detector on a render-stage dataset: OPD metrics (``metrics.opd_metrics``)."""
from __future__ import annotations

import numpy as np
import torch
from tqdm import tqdm

from perception.detector.dataset import ShardDataset
from perception.detector.metrics import opd_metrics
from perception.detector.model import PartDetector
from perception.detector.predict import detect


def ground_truth(data: ShardDataset, i: int) -> dict:
    t = data.target(i)
    return {"masks": t["masks"].numpy().astype(bool), "labels": t["labels"].numpy(),
            "motion_type": t["motion_type"].numpy(), "axis": t["axis"].numpy(), "origin": t["origin"].numpy(),
            "diagonal": float(t["diagonal"])}


def evaluate_detector(model: PartDetector, data: ShardDataset, device: str = "cpu", batch_size: int = 8,
                      progress: bool = True) -> dict:
    """OPD metrics of ``model`` over every frame of ``data``."""
    return opd_metrics(*collect(model, data, device, batch_size, progress))


def collect(model: PartDetector, data: ShardDataset, device: str = "cpu", batch_size: int = 8,
            progress: bool = True) -> tuple[list[dict], list[dict]]:
    """Ground truth and plain detections of every frame of ``data`` (inputs of ``opd_metrics``)."""
    gts, preds = [], []
    for s in tqdm(range(0, len(data), batch_size), desc="eval detector", disable=not progress):
        idx = range(s, min(s + batch_size, len(data)))
        images = np.stack([data.image(i).numpy() for i in idx])
        k = np.stack([np.asarray(data.frames[i]["intrinsics"]) for i in idx])
        preds += detect(model, torch.from_numpy(images), k, device, batch_size)
        gts += [ground_truth(data, i) for i in idx]
    return gts, preds
