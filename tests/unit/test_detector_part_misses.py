"""The per-part miss study (benchmarks/studies/detector_part_misses.py) on hand-made masks."""
import numpy as np

from benchmarks.studies.detector_part_misses import part_rows, summary


def _mask(r0, r1, c0, c1, size=32):
    m = np.zeros((size, size), bool)
    m[r0:r1, c0:c1] = True
    return m


def test_found_typed_and_binned():
    drawer, door, small = _mask(0, 8, 0, 16), _mask(10, 32, 0, 32), _mask(30, 32, 0, 4)  # 128, 704, 8 px
    gts = [{"masks": np.stack([drawer, door, small]), "labels": np.array([1, 2, 1])}]
    # the drawer found but called a door, the door found rightly, a low-score duplicate ignored, the small one
    # missed (its best overlap is the door that contains it, IoU 0.01)
    preds = [{"masks": np.stack([drawer, door, drawer]), "labels": np.array([2, 2, 1]), "scores": np.array([0.9, 0.8, 0.1])}]
    rows = part_rows(gts, preds, min_score=0.3)
    assert [(r[0], r[1], round(r[2], 2), r[3]) for r in rows] == [(1, 128, 1.0, 2), (2, 704, 1.0, 2), (1, 8, 0.01, 2)]
    out = summary(rows)
    assert (out["drawer"]["parts"], out["drawer"]["found"], out["drawer"]["typed_right"]) == (2, 1, 0)
    assert out["drawer"]["area_64_150"] == [1, 1, 0] and out["drawer"]["area_16_64"] == [0, 0, 0]
    assert out["door"]["area_400_up"] == [1, 1, 1] and "lid" not in out


def test_no_detection_is_a_miss():
    gts = [{"masks": _mask(0, 8, 0, 16)[None], "labels": np.array([1])}]
    preds = [{"masks": np.zeros((0, 32, 32), bool), "labels": np.zeros(0, int), "scores": np.zeros(0)}]
    assert part_rows(gts, preds, 0.3) == [(1, 128, 0.0, -1)]
