"""Affordance metrics: average precision (PR-AUC) of per-pixel scores against interaction labels."""
from __future__ import annotations

import numpy as np


def pr_auc(scores: np.ndarray, labels: np.ndarray) -> float | None:
    """Average precision (the step-wise area under the precision-recall curve) of ``scores`` (N,) for
    binary ``labels`` (N,); ties are broken by order (stable sort). None (JSON null) when there is no
    positive: the metric is undefined, and metrics files are strict JSON."""
    labels = np.asarray(labels, dtype=bool)
    if labels.sum() == 0:
        return None
    order = np.argsort(-np.asarray(scores, dtype=np.float64), kind="stable")
    hits = labels[order]
    precision = np.cumsum(hits) / np.arange(1, len(hits) + 1)
    return float(precision[hits].mean())


def success_rate(successes: list[bool]) -> float | None:
    """The fraction of ``successes`` that are true; None (JSON null) for an empty list."""
    return float(np.mean(successes)) if len(successes) else None
