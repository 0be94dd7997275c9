"""Evaluate a detector on a render-stage dataset: OPD metrics (``metrics.opd_metrics``)."""
from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import torch
from tqdm import tqdm

from perception.detector.dataset import ShardDataset
from perception.detector.metrics import opd_metrics
from perception.detector.model import PartDetector
from perception.detector.predict import detect
from perception.detector.refine import RefineConfig


def ground_truth(data: ShardDataset, i: int) -> dict:
    t = data.target(i)
    return {"masks": t["masks"].numpy().astype(bool), "labels": t["labels"].numpy(),
            "motion_type": t["motion_type"].numpy(), "axis": t["axis"].numpy(), "origin": t["origin"].numpy(),
            "diagonal": float(t["diagonal"])}


def evaluate_detector(model: PartDetector, data: ShardDataset, device: str = "cpu", batch_size: int = 8,
                      progress: bool = True, refine: RefineConfig = RefineConfig()) -> dict:
    """OPD metrics of ``model`` over every frame of ``data``."""
    return opd_metrics(*collect(model, data, device, batch_size, progress, refine))


def head_only(preds: list[dict]) -> list[dict]:
    """``preds`` with the motion head's own axes and origins (undoing the depth refinement)."""
    return [p | {"axis": p.get("axis_head", p["axis"]), "origin": p.get("origin_head", p["origin"])} for p in preds]


def collect(model: PartDetector, data: ShardDataset, device: str = "cpu", batch_size: int = 8,
            progress: bool = True, refine: RefineConfig = RefineConfig()) -> tuple[list[dict], list[dict]]:
    """Ground truth and detections of every frame of ``data`` (inputs of ``opd_metrics``), axes and origins
    refined on the frames' depth (``refine``; ``head_only`` recovers the head's)."""
    gts, preds = [], []
    for s in tqdm(range(0, len(data), batch_size), desc="eval detector", disable=not progress):
        idx = range(s, min(s + batch_size, len(data)))
        images = np.stack([data.image(i).numpy() for i in idx])
        k = np.stack([np.asarray(data.frames[i]["intrinsics"]) for i in idx])
        depth = np.stack([data.depth[i] for i in idx])
        preds += detect(model, torch.from_numpy(images), k, device, batch_size, depth, refine)
        gts += [ground_truth(data, i) for i in idx]
    return gts, preds


def collect_splits(model: PartDetector, splits: Iterable[ShardDataset], device: str = "cpu", progress: bool = True,
                   refine: RefineConfig = RefineConfig()) -> list[tuple[list[dict], list[dict]]]:
    """``collect`` of each dataset in ``splits`` (a generator holds one split in memory at a time); ``pooled``
    joins the results."""
    return [collect(model, data, device, progress=progress, refine=refine) for data in splits]


def pooled(per_split: list[tuple[list[dict], list[dict]]]) -> tuple[list[dict], list[dict]]:
    """The ground truth and detections of several ``collect`` results as one set (one mAP over all frames)."""
    return [g for gts, _ in per_split for g in gts], [p for _, preds in per_split for p in preds]
