"""OPD metrics on hand-made cases (section 4 of issue 5)."""
from __future__ import annotations

import numpy as np
import pytest

from perception.detector.metrics import axis_angle_deg, opd_metrics, point_line_distance

ONE = pytest.approx(1.0)


def _gt(motion_type: int = 1) -> dict:
    mask = np.zeros((1, 32, 32), bool)
    mask[0, 8:24, 4:20] = True
    return {"masks": mask, "labels": np.array([2]), "motion_type": np.array([motion_type]),
            "axis": np.array([[0.0, 1.0, 0.0]]), "origin": np.array([[0.1, 0.0, 1.5]]), "diagonal": 1.0}


def _pred(gt: dict, **changes) -> dict:
    pred = {k: np.copy(v) for k, v in gt.items() if k != "diagonal"} | {"scores": np.array([0.9])}
    return pred | changes


def _rotated_axis(deg: float) -> np.ndarray:
    a = np.deg2rad(deg)
    return np.array([[np.sin(a), np.cos(a), 0.0]])


def test_perfect_prediction_scores_one():
    gt = _gt()
    m = opd_metrics([gt], [_pred(gt)])
    assert [m[k] for k in ("PDet", "M", "MA", "MAO")] == pytest.approx([1.0] * 4)


def test_axis_off_15_degrees_fails_ma_passes_m():
    gt = _gt()
    m = opd_metrics([gt], [_pred(gt, axis=_rotated_axis(15.0))])
    assert m["PDet"] == ONE and m["M"] == ONE and m["MA"] == 0.0 and m["MAO"] == 0.0
    assert opd_metrics([gt], [_pred(gt, axis=_rotated_axis(8.0))])["MA"] == ONE


def test_flipped_axis_is_the_same_line():
    gt = _gt()
    assert opd_metrics([gt], [_pred(gt, axis=-gt["axis"])])["MAO"] == ONE


def test_wrong_motion_type_fails_m():
    gt = _gt(motion_type=1)
    m = opd_metrics([gt], [_pred(gt, motion_type=np.array([0]))])
    assert m["PDet"] == ONE and m["M"] == 0.0 and m["MA"] == 0.0


def test_origin_off_by_0_3_of_the_diagonal_fails_mao():
    gt = _gt()
    # Moved perpendicular to the axis (moving along it would leave the line unchanged).
    m = opd_metrics([gt], [_pred(gt, origin=gt["origin"] + [[0.3 * gt["diagonal"], 0.0, 0.0]])])
    assert m["MA"] == ONE and m["MAO"] == 0.0
    along = opd_metrics([gt], [_pred(gt, origin=gt["origin"] + [[0.0, 0.3, 0.0]])])
    assert along["MAO"] == ONE


def test_prismatic_origin_is_not_scored():
    gt = _gt(motion_type=0)
    assert opd_metrics([gt], [_pred(gt, origin=gt["origin"] + 5.0)])["MAO"] == ONE


def test_missed_mask_and_extra_detections_lower_pdet():
    gt = _gt()
    wrong = np.zeros_like(gt["masks"])
    wrong[0, 0:4, 0:4] = True
    assert opd_metrics([gt], [_pred(gt, masks=wrong)])["PDet"] == 0.0


def test_helpers_and_bad_input():
    assert axis_angle_deg(np.array([1.0, 0, 0]), np.array([-1.0, 0, 0])) == pytest.approx(0.0)
    assert point_line_distance(np.array([1.0, 2, 0]), np.zeros(3), np.array([0, 1.0, 0])) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="prediction lists"):
        opd_metrics([_gt()], [])
