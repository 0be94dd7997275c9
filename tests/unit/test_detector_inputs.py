"""Detector pieces without rendering: bad dataset dirs, origin encoding, config-driven errors."""
from __future__ import annotations

import json

import pytest
import torch

from perception.detector.dataset import DatasetError, ShardDataset, closest_point_on_line
from perception.detector.model import decode_origin, encode_origin


def test_dataset_dir_without_manifest_is_refused(tmp_path):
    with pytest.raises(DatasetError, match="no manifest.json there"):
        ShardDataset(tmp_path, 128)
    with pytest.raises(DatasetError, match="no such directory"):
        ShardDataset(tmp_path / "missing", 128)
    (tmp_path / "manifest.json").write_text(json.dumps({"shards": []}))
    with pytest.raises(DatasetError, match="no complete shard"):
        ShardDataset(tmp_path, 128)


def test_origin_encoding_round_trips():
    k = torch.tensor([[110.0, 0, 64], [0, 110.0, 64], [0, 0, 1]])
    boxes = torch.tensor([[10.0, 20, 50, 90], [0, 0, 128, 128]])
    origin = torch.tensor([[0.1, -0.2, 1.5], [-0.3, 0.05, 2.2]])
    assert torch.allclose(decode_origin(boxes, encode_origin(boxes, origin, k), k), origin, atol=1e-5)


def test_closest_point_on_line():
    import numpy as np

    p = closest_point_on_line(np.zeros(3), np.array([0.0, 2.0, 0.0]), np.array([1.0, 3.0, 0.0]))
    assert np.allclose(p, [0.0, 3.0, 0.0])


def test_unknown_backbone_and_norm_are_named():
    from perception.detector.config import DetectorConfig
    from perception.detector.model import PartDetector

    with pytest.raises(ValueError, match="model.backbone='vgg16'"):
        PartDetector(DetectorConfig(backbone="vgg16"))
    with pytest.raises(ValueError, match="model.norm='layer'"):
        PartDetector(DetectorConfig(norm="layer"))


def test_checkpoint_that_is_not_one(tmp_path):
    from perception.detector.checkpoint import CheckpointError, load_checkpoint

    bad = tmp_path / "step_0000001.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="not a readable torch checkpoint"):
        load_checkpoint(bad)
    torch.save({"weights": 1}, bad)
    with pytest.raises(CheckpointError, match="not a detector checkpoint"):
        load_checkpoint(bad)


def test_mirror_negates_camera_x_and_is_its_own_inverse():
    from perception.detector.dataset import mirror

    k = torch.tensor([[110.0, 0, 64], [0, 110.0, 64], [0, 0, 1]])
    image = torch.rand(4, 128, 128)
    masks = torch.zeros(1, 128, 128, dtype=torch.uint8)
    masks[0, 30:50, 10:40] = 1
    target = {"boxes": torch.tensor([[10.0, 30, 40, 50]]), "masks": masks, "intrinsics": k,
              "axis": torch.tensor([[0.6, 0.8, 0.0]]), "origin": torch.tensor([[0.2, -0.1, 1.5]])}
    flipped_image, flipped = mirror(image, target)
    assert torch.equal(flipped["boxes"], torch.tensor([[88.0, 30, 118, 50]]))
    rows, cols = torch.nonzero(flipped["masks"][0], as_tuple=True)
    assert (int(cols.min()), int(cols.max()) + 1) == (88, 118)
    assert torch.allclose(flipped["axis"], torch.tensor([[-0.6, 0.8, 0.0]]))
    assert torch.allclose(flipped["origin"], torch.tensor([[-0.2, -0.1, 1.5]]))
    # the origin's pixel column mirrors with the image: u = fx x / z + cx -> W - u
    u = lambda o: float(k[0, 0] * o[0, 0] / o[0, 2] + k[0, 2])  # noqa: E731
    assert abs(u(flipped["origin"]) - (128 - u(target["origin"]))) < 1e-4
    back_image, back = mirror(flipped_image, flipped)
    assert torch.equal(back_image, image)
    assert all(torch.equal(back[key], target[key]) for key in target)


def test_mirror_refuses_an_off_centre_camera():
    from perception.detector.dataset import mirror

    k = torch.tensor([[110.0, 0, 60], [0, 110.0, 64], [0, 0, 1]])
    target = {"boxes": torch.zeros(0, 4), "masks": torch.zeros(0, 128, 128), "intrinsics": k,
              "axis": torch.zeros(0, 3), "origin": torch.zeros(0, 3)}
    with pytest.raises(ValueError, match="centred principal point"):
        mirror(torch.zeros(4, 128, 128), target)


def test_link_boundary_marks_pixels_next_to_another_link():
    import numpy as np

    from perception.detector.dataset import link_boundary

    mask = np.array([[-1, -1, 0, 0], [-1, 1, 1, 0], [-1, 1, 1, 0]])
    assert link_boundary(mask).tolist() == [[0, 1, 1, 0], [1, 1, 1, 1], [1, 1, 1, 1]]
    assert not link_boundary(np.zeros((3, 3), dtype=int)).any()


def test_checkpoint_without_the_added_fields_loads_as_it_was_trained(tmp_path):
    import dataclasses

    from perception.checkpoint_io import save_atomic
    from perception.detector.checkpoint import load_detector
    from perception.detector.config import DetectorConfig
    from perception.detector.model import PartDetector

    old = DetectorConfig(image_size=64, fpn_channels=32, box_head_dim=64, mask_head_channels=32, motion_hidden=64,
                         head_norm=False, semantic_head=False, boundary_head=False, rpn_pre_nms_train=1000,
                         roi_sampling_ratio=2)
    added = ("head_norm", "semantic_head", "boundary_head", "nms_iou", "rpn_pre_nms_train", "roi_sampling_ratio")
    saved = {k: v for k, v in old.as_dict().items() if k not in added}
    weights = {k: v for k, v in PartDetector(old).state_dict().items() if k != "type_counts"}
    path = save_atomic({"model": weights, "model_config": saved, "step": 1},
                       tmp_path / "checkpoints" / "step_0000001.pt")
    model = load_detector(path)
    assert model.config == old and model.semantic is None
    assert dataclasses.asdict(model.config)["head_norm"] is False
    assert not model.type_counts.any(), "no counts: the motion head's types alone"


def test_the_nms_iou_reaches_the_box_head():
    from perception.detector.config import DetectorConfig
    from perception.detector.model import PartDetector

    small = dict(image_size=64, fpn_channels=32, box_head_dim=64, mask_head_channels=32, motion_hidden=64)
    assert PartDetector(DetectorConfig(**small)).rcnn.roi_heads.nms_thresh == 0.3
    assert PartDetector(DetectorConfig(**small, nms_iou=0.5)).rcnn.roi_heads.nms_thresh == 0.5


def test_the_roi_sampling_ratio_reaches_every_pooler_and_the_pre_nms_count_the_rpn():
    from perception.detector.config import DetectorConfig
    from perception.detector.model import PartDetector

    small = dict(image_size=64, fpn_channels=32, box_head_dim=64, mask_head_channels=32, motion_hidden=64)
    for ratio in (1, 2):
        model = PartDetector(DetectorConfig(**small, roi_sampling_ratio=ratio, rpn_pre_nms_train=300))
        heads = model.rcnn.roi_heads
        assert {heads.box_roi_pool.sampling_ratio, heads.mask_roi_pool.sampling_ratio,
                model.motion_pool.sampling_ratio} == {ratio}
        assert model.rcnn.rpn._pre_nms_top_n["training"] == 300


def test_type_prior_lets_the_category_decide_where_the_training_data_ties_them():
    from perception.detector.model import type_prior

    logits = torch.tensor([[0.0, 0.5, -2.0], [0.0, 0.5, -2.0]])  # the head leans revolute
    labels = torch.tensor([1, 2])  # drawer, door
    counts = torch.zeros(4, 3)
    counts[1] = torch.tensor([500.0, 0.0, 0.0])  # every training drawer slid
    counts[2] = torch.tensor([60.0, 40.0, 0.0])  # doors: more slid than hinged, too few to overrule the head
    out = type_prior(logits, labels, counts)
    assert out.argmax(-1).tolist() == [0, 1]
    assert torch.allclose(torch.softmax(type_prior(logits, labels, torch.zeros(4, 3)), -1), torch.softmax(logits, -1))
    assert type_prior(logits[:0], labels[:0], counts).shape == (0, 3)


def _detections(boxes, labels, scores, size=16):
    n = len(boxes)
    masks = torch.zeros(n, 1, size, size)
    for i, (x0, y0, x1, y1) in enumerate(boxes):
        masks[i, 0, y0:y1, x0:x1] = 0.9
    axis = torch.tensor([[0.6, 0.8, 0.0]]).repeat(n, 1)
    return {"boxes": torch.tensor(boxes, dtype=torch.float32), "labels": torch.tensor(labels),
            "scores": torch.tensor(scores), "masks": masks, "type_logits": torch.zeros(n, 3),
            "axis": axis, "origin_params": torch.tensor([[0.3, -0.1, 0.5]]).repeat(n, 1)}


def test_mirror_tta_maps_the_mirror_back_and_fuses_agreeing_detections():
    from perception.detector.tta import fuse, unmirror

    plain = _detections([[2, 2, 8, 10], [10, 3, 15, 9]], [1, 2], [0.9, 0.6])
    mirrored = plain | {"boxes": torch.tensor([[8.0, 2, 14, 10], [1, 3, 6, 9]]), "masks": plain["masks"].flip(-1),
                        "axis": plain["axis"] * torch.tensor([-1.0, 1, 1]),
                        "origin_params": plain["origin_params"] * torch.tensor([-1.0, 1, 1])}
    back = unmirror(mirrored, 16)
    for key in ("boxes", "masks", "axis", "origin_params"):
        assert torch.allclose(back[key], plain[key])
    fused = fuse(plain, back, keep=20)
    assert torch.allclose(fused["scores"], plain["scores"]) and torch.allclose(fused["boxes"], plain["boxes"])
    # a detection only one view finds keeps half its score; the other category's box never pairs with it
    other = _detections([[2, 2, 8, 10]], [2], [0.8])
    lonely = fuse(plain, other, keep=20)
    assert sorted(lonely["scores"].tolist()) == pytest.approx(sorted([0.45, 0.3, 0.4]))
    assert len(fuse(plain, other, keep=2)["scores"]) == 2


def test_the_model_with_mirror_tta_returns_detections_of_the_plain_format():
    import dataclasses

    from perception.detector.config import DetectorConfig
    from perception.detector.model import PartDetector

    cfg = DetectorConfig(image_size=64, anchor_scale=4.0, fpn_channels=32, box_head_dim=64, mask_head_channels=32,
                         motion_hidden=64, score_threshold=0.0)
    with torch.random.fork_rng():
        torch.manual_seed(0)
        model = PartDetector(cfg).eval()
        images = torch.rand(2, 4, 64, 64)
    with torch.no_grad():
        fused = model(images)
        model.config = dataclasses.replace(cfg, flip_tta=False)
        plain = model(images)
    for a, b in zip(fused, plain):
        assert set(a) == set(b) and len(a["scores"]) <= cfg.detections_per_image
        assert a["masks"].shape[1:] == (1, 64, 64) and torch.allclose(a["axis"].norm(dim=-1), torch.ones(len(a["axis"])))
