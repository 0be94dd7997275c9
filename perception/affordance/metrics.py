"""Affordance metrics: average precision (PR-AUC) of per-pixel scores against interaction labels."""
from __future__ import annotations

import numpy as np


def pr_auc(scores: np.ndarray, labels: np.ndarray) -> float:
    """Average precision (the step-wise area under the precision-recall curve) of ``scores`` (N,) for
    binary ``labels`` (N,); ties are broken by order (stable sort). NaN when there is no positive."""
    labels = np.asarray(labels, dtype=bool)
    if labels.sum() == 0:
        return float("nan")
    order = np.argsort(-np.asarray(scores, dtype=np.float64), kind="stable")
    hits = labels[order]
    precision = np.cumsum(hits) / np.arange(1, len(hits) + 1)
    return float(precision[hits].mean())


def success_rate(successes: list[bool]) -> float:
    return float(np.mean(successes)) if len(successes) else float("nan")
