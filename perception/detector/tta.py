"""Mirror test-time augmentation: an image's detections fused with those of its left-right mirror.

A mirrored cabinet is still a cabinet (``dataset.mirror``), so the detector sees each image twice. The
mirror's detections are mapped back (boxes and masks flipped; camera x -> -x for the axis, and the origin's
offset from its box centre negates: exact for a centred principal point, as the world's cameras have),
matched one-to-one to the plain ones (same category, box IoU >= ``iou``, greedily by score), and each pair
averaged: box, mask probabilities, score, type logits, axis (sign-aligned) and origin. A detection found in
only one of the two keeps its box and mask at half its score, so parts both views agree on rank first.
"""
from __future__ import annotations

import torch
import torch.nn.functional as F
from torchvision.ops import box_iou

FIELDS = ("boxes", "labels", "scores", "masks", "type_logits", "axis", "origin_params")


def unmirror(det: dict, width: int) -> dict:
    """Detections of a left-right mirrored ``width``-pixel image in the original image's frame."""
    boxes = det["boxes"].clone()
    boxes[:, [0, 2]] = width - det["boxes"][:, [2, 0]]
    sign = torch.tensor([-1.0, 1.0, 1.0], device=boxes.device)
    return det | {"boxes": boxes, "masks": det["masks"].flip(-1), "axis": det["axis"] * sign,
                  "origin_params": det["origin_params"] * sign}


def _pairs(a: dict, b: dict, iou: float) -> list[tuple[int, int]]:
    if len(a["boxes"]) == 0 or len(b["boxes"]) == 0:
        return []
    overlap = box_iou(a["boxes"], b["boxes"]) * (a["labels"][:, None] == b["labels"][None, :])
    pairs, taken = [], torch.zeros(len(b["boxes"]), dtype=torch.bool, device=overlap.device)
    for i in torch.argsort(a["scores"], descending=True).tolist():
        row = overlap[i].masked_fill(taken, -1.0)
        j = int(row.argmax())
        if row[j] >= iou:
            pairs.append((i, j))
            taken[j] = True
    return pairs


def fuse(a: dict, b: dict, keep: int, iou: float = 0.5) -> dict:
    """One image's plain detections ``a`` and mirror detections ``b`` (``unmirror``-ed), fused (module
    docstring); at most ``keep``, by score."""
    pairs = _pairs(a, b, iou)
    ia = torch.tensor([i for i, _ in pairs], dtype=torch.long)
    ib = torch.tensor([j for _, j in pairs], dtype=torch.long)
    both = {k: (a[k][ia] + b[k][ib]) / 2 for k in FIELDS if k not in ("labels", "axis")}
    both["labels"] = a["labels"][ia]
    flip = torch.where((a["axis"][ia] * b["axis"][ib]).sum(-1, keepdim=True) < 0, -1.0, 1.0)
    both["axis"] = F.normalize(a["axis"][ia] + flip * b["axis"][ib], dim=-1, eps=1e-6)
    alone = [_single(d, sorted(set(range(len(d["boxes"]))) - set(idx.tolist()))) for d, idx in ((a, ia), (b, ib))]
    out = {k: torch.cat([both[k], alone[0][k], alone[1][k]]) for k in FIELDS}
    order = torch.argsort(out["scores"], descending=True)[:keep]
    return {k: v[order] for k, v in out.items()}


def _single(det: dict, rows: list[int]) -> dict:
    idx = torch.tensor(rows, dtype=torch.long)
    return {k: det[k][idx] * (0.5 if k == "scores" else 1) for k in FIELDS}
