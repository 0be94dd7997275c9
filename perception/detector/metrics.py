"""OPD's detection + motion metrics: PDet, M, MA, MAO (mask mAP at IoU 0.5, pycocotools).

Following OPD (Jiang et al. 2022), every metric is a mask mAP@0.5 over part categories; for M / MA / MAO a
detection matched to a ground-truth part (pycocotools' greedy matching) only counts as a true positive
when, in addition,
- M: its motion type equals the part's;
- MA: and its axis is within ``axis_deg`` (10 deg) of the part's axis, as lines (sign-free, as OPD);
- MAO: and, for revolute parts only, its origin is within ``origin_frac`` (0.25) of the object's
  diagonal from the ground-truth axis line (OPD's origin error is the point-to-line distance).
Otherwise it counts as a false positive.

Inputs are plain per-image dicts (numpy): ground truth ``{"masks": (N, H, W) bool, "labels": (N,) int,
"motion_type": (N,), "axis": (N, 3), "origin": (N, 3), "diagonal": float}``, predictions the same plus
``"scores": (M,)`` (masks binarised).
"""
from __future__ import annotations

import contextlib
import io

import numpy as np
from pycocotools import mask as mask_utils
from pycocotools.coco import COCO
from pycocotools.cocoeval import COCOeval

from perception.dataset.annotate import CATEGORIES


def axis_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between two axes as lines (0..90 degrees)."""
    cos = abs(float(a @ b)) / max(np.linalg.norm(a) * np.linalg.norm(b), 1e-12)
    return float(np.degrees(np.arccos(min(cos, 1.0))))


def point_line_distance(point: np.ndarray, origin: np.ndarray, axis: np.ndarray) -> float:
    """Distance (metres) from ``point`` (3,) to the line ``origin + t * axis``."""
    axis = axis / np.linalg.norm(axis)
    d = point - origin
    return float(np.linalg.norm(d - (d @ axis) * axis))


def _rle(mask: np.ndarray) -> dict:
    rle = mask_utils.encode(np.asfortranarray(mask.astype(np.uint8)))
    rle["counts"] = rle["counts"].decode("ascii")
    return rle


def _coco(gts: list[dict], preds: list[dict]) -> tuple[COCO, COCO, dict[int, tuple[int, int]], dict[int, tuple]]:
    images, anns, dets, gt_ref, dt_ref = [], [], [], {}, {}
    for i, (gt, pr) in enumerate(zip(gts, preds)):
        h, w = gt["masks"].shape[1:] if len(gt["masks"]) else pr["masks"].shape[1:]
        images.append({"id": i, "width": int(w), "height": int(h)})
        for j, m in enumerate(gt["masks"]):
            rle = _rle(m)
            ann_id = len(anns) + 1
            anns.append({"id": ann_id, "image_id": i, "category_id": int(gt["labels"][j]), "segmentation": rle,
                         "area": float(m.sum()), "bbox": list(mask_utils.toBbox(rle | {"counts": rle["counts"].encode()})),
                         "iscrowd": 0})
            gt_ref[ann_id] = (i, j)
        for j, m in enumerate(pr["masks"]):
            det_id = len(dets) + 1
            dets.append({"id": det_id, "image_id": i, "category_id": int(pr["labels"][j]), "segmentation": _rle(m),
                         "score": float(pr["scores"][j])})
            dt_ref[det_id] = (i, j)
    coco_gt = COCO()
    coco_gt.dataset = {"images": images, "annotations": anns,
                       "categories": [{"id": k + 1, "name": n} for k, n in enumerate(CATEGORIES)]}
    with contextlib.redirect_stdout(io.StringIO()):
        coco_gt.createIndex()
        coco_dt = coco_gt.loadRes(dets) if dets else COCO()
    return coco_gt, coco_dt, gt_ref, dt_ref


def _motion_ok(level: str, gt: dict, j: int, pr: dict, k: int, axis_deg: float, origin_frac: float) -> bool:
    if int(pr["motion_type"][k]) != int(gt["motion_type"][j]):
        return False
    if level == "M" or int(gt["motion_type"][j]) == 2:  # a fixed part has no axis to get wrong
        return True
    if axis_angle_deg(pr["axis"][k], gt["axis"][j]) > axis_deg:
        return False
    if level == "MA" or int(gt["motion_type"][j]) != 1:
        return True
    dist = point_line_distance(np.asarray(pr["origin"][k]), np.asarray(gt["origin"][j]), np.asarray(gt["axis"][j]))
    return dist <= origin_frac * float(gt["diagonal"])


def _matched_pairs(ev: COCOeval, gt_ref: dict, dt_ref: dict):
    """Yield (eval image, detection index, image i, gt part j, predicted part k) for every detection that
    pycocotools matched to a ground-truth part."""
    for e in ev.evalImgs:
        if e is None:
            continue
        for d, det_id in enumerate(e["dtIds"]):
            gt_id = int(e["dtMatches"][0, d])
            if gt_id == 0:
                continue
            (i, j), (_, k) = gt_ref[gt_id], dt_ref[det_id]
            yield e, d, i, j, k


def _matched_errors(ev: COCOeval, gts: list[dict], preds: list[dict], gt_ref: dict, dt_ref: dict) -> dict:
    """Diagnostics over detections matched at IoU 0.5: motion-type accuracy, median axis error (deg) and
    median origin error (fraction of the diagonal, revolute parts)."""
    types, axes, origins = [], [], []
    for _, _, i, j, k in _matched_pairs(ev, gt_ref, dt_ref):
        gt, pr = gts[i], preds[i]
        types.append(int(pr["motion_type"][k]) == int(gt["motion_type"][j]))
        axes.append(axis_angle_deg(pr["axis"][k], gt["axis"][j]))
        if int(gt["motion_type"][j]) == 1:
            dist = point_line_distance(np.asarray(pr["origin"][k]), np.asarray(gt["origin"][j]),
                                       np.asarray(gt["axis"][j]))
            origins.append(dist / max(float(gt["diagonal"]), 1e-9))
    nan = None  # JSON-friendly "not defined" (no matched detection)
    return {"matched": len(types), "type_accuracy": float(np.mean(types)) if types else nan,
            "median_axis_error_deg": float(np.median(axes)) if axes else nan,
            "median_origin_error_frac": float(np.median(origins)) if origins else nan}


def opd_metrics(gts: list[dict], preds: list[dict], axis_deg: float = 10.0, origin_frac: float = 0.25) -> dict:
    """``{"PDet", "M", "MA", "MAO"}`` in [0, 1] (mAP@0.5 averaged over categories that have parts), plus
    counts. -1 entries of pycocotools (no ground truth for a category) are left out of the mean."""
    if len(gts) != len(preds):
        raise ValueError(f"{len(gts)} ground-truth images but {len(preds)} prediction lists")
    n_gt = sum(len(g["masks"]) for g in gts)
    out = {"images": len(gts), "parts": n_gt, "detections": sum(len(p["masks"]) for p in preds)}
    if n_gt == 0:
        raise ValueError("no ground-truth parts to evaluate against")
    coco_gt, coco_dt, gt_ref, dt_ref = _coco(gts, preds)
    for level in ("PDet", "M", "MA", "MAO"):
        if not len(coco_dt.getAnnIds()):
            out[level] = 0.0
            continue
        ev = COCOeval(coco_gt, coco_dt, "segm")
        ev.params.iouThrs = np.array([0.5])
        ev.params.areaRng, ev.params.areaRngLbl = [[0, 1e10]], ["all"]
        ev.params.maxDets = [100]
        with contextlib.redirect_stdout(io.StringIO()):
            ev.evaluate()
            if level == "PDet":
                out |= _matched_errors(ev, gts, preds, gt_ref, dt_ref)
            else:
                # list(): the generator reads dtMatches, which this loop edits
                for e, d, i, j, k in list(_matched_pairs(ev, gt_ref, dt_ref)):
                    if not _motion_ok(level, gts[i], j, preds[i], k, axis_deg, origin_frac):
                        e["dtMatches"][0, d] = 0  # a false positive; the part stays unfound
            ev.accumulate()
        precision = ev.eval["precision"][0, :, :, 0, 0]  # (recall, category)
        per_cat = [precision[:, c].mean() for c in range(precision.shape[1]) if (precision[:, c] > -1).all()]
        out[level] = float(np.mean(per_cat)) if per_cat else 0.0
    return out
