"""Affordance pieces without simulation: PR-AUC, pull directions, normals, the U-Net's shapes and errors."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from perception.affordance.interactions import pull_direction, surface_normals
from perception.affordance.metrics import pr_auc
from perception.affordance.model import ActionabilityUNet, UNetConfig


def test_pr_auc_exact_values():
    assert pr_auc(np.array([0.9, 0.8, 0.1]), np.array([1, 1, 0])) == pytest.approx(1.0)
    # ranks: pos at 1 and 3 -> precision 1 and 2/3
    assert pr_auc(np.array([0.9, 0.8, 0.1]), np.array([1, 0, 1])) == pytest.approx((1 + 2 / 3) / 2)
    assert pr_auc(np.array([0.5]), np.array([0])) is None  # undefined: JSON null, never NaN


def test_pull_directions():
    assert np.allclose(pull_direction("PullH", np.array([-0.8, 0.0, 0.6])), [-1.0, 0.0, 0.0])
    assert np.allclose(pull_direction("PullV", np.array([-1.0, 0.0, 0.0])), [0.0, 0.0, -1.0])
    with pytest.raises(ValueError, match="PullX"):
        pull_direction("PullX", np.zeros(3))


def test_normals_of_a_plane_face_the_eye():
    ys, zs = np.meshgrid(np.linspace(0, 1, 8), np.linspace(1, 0, 8))
    points = np.stack([np.zeros_like(ys), ys, zs], axis=-1)  # the plane x = 0
    n = surface_normals(points, np.ones((8, 8), bool), eye=np.array([-2.0, 0.5, 0.5]))
    assert np.allclose(n[3, 3], [-1.0, 0.0, 0.0])


def test_unet_shapes_and_wrong_size():
    model = ActionabilityUNet(UNetConfig(base_channels=4, levels=3, image_size=32))
    assert model(torch.zeros(2, 4, 32, 32)).shape == (2, 2, 32, 32)
    with pytest.raises(ValueError, match=r"expected \(B, 4, 32, 32\)"):
        model(torch.zeros(1, 3, 32, 32))


def _synthetic_dataset(root, frames: int = 6, size: int = 16, shards: int = 2, config: dict | None = None):
    """An interaction dataset on disk without simulation: the right half of each image is a movable part
    (bright), PullH succeeds on it and PullV fails; the left half is a fixed body (dark)."""
    from perception.dataset.shards import update_manifest, write_shard

    rng = np.random.default_rng(0)
    per_shard = frames // shards
    for s in range(shards):
        rgb = np.zeros((per_shard, size, size, 3), np.uint8)
        rgb[:, :, size // 2:] = 200
        rgb[:, :, :size // 2] = 60
        mask = np.zeros((per_shard, size, size), np.int16)
        mask[:, :, size // 2:] = 1
        movable = mask == 1
        rows = []
        for f in range(per_shard):
            for _ in range(4):
                r, c = int(rng.integers(size)), int(rng.integers(size // 2, size))
                rows += [(f, r, c, 0, True), (f, r, c, 1, False)]
        t = np.array(rows)
        arrays = {"rgb": rgb, "depth": np.ones((per_shard, size, size), np.float32), "mask": mask,
                  "movable": movable, "frame": t[:, 0], "pixel": t[:, 1:3], "primitive": t[:, 3],
                  "success": t[:, 4].astype(bool), "joint_change": np.zeros(len(t)), "cosine": np.zeros(len(t))}
        write_shard(root, s, arrays, {"frames": {"frames": [{"object": f"obj{s}", "object_index": s}] * per_shard},
                                      "summary": {"frames": per_shard, "interactions": len(t),
                                                  "successes": int(t[:, 4].sum()), "objects": [f"obj{s}"]}})
    update_manifest(root, config or {"synthetic": True}, shards)
    return root


def test_interaction_dataset_keeps_bool_masks_and_nonnegative_weights(tmp_path):
    """Regression: ``bool + 0`` during loading made ``movable`` int64, so ``~movable`` was -1/-2 and every
    free negative got a negative weight (the loss normalised by a negative sum: training fought the labels)."""
    from perception.affordance.train import InteractionDataset

    data = InteractionDataset(_synthetic_dataset(tmp_path), 16)
    assert data.movable.dtype == bool and data.success.dtype == bool
    assert sorted(set(data.frame.tolist())) == list(range(6)), "frame indices are offset per shard"
    target, weight = data.labels(3, negative_weight=0.05, positive_weight=3.0)
    assert (weight >= 0).all()
    assert torch.allclose(weight[:, :, :8], torch.full((2, 16, 8), 0.05)), "fixed pixels: free negatives"
    sel = data.frame == 3
    r, c = data.pixel[sel].T
    assert torch.equal(target[data.primitive[sel], r, c], torch.from_numpy(data.success[sel]).float())
    assert set(weight[data.primitive[sel], r, c].tolist()) == {1.0, 3.0}
    _, balanced = data.labels(3, negative_weight=1.5, positive_weight=3.0, background_weight=0.1)
    assert (balanced >= 0).all()
    for p in range(2):  # per primitive: labels sum to 1, the fixed half to 1.5 (no background in this image)
        on = torch.zeros(16, 16, dtype=torch.bool)
        on[tuple(torch.from_numpy(data.pixel[sel & (data.primitive == p)]).T)] = True
        assert float(balanced[p][on].sum()) == pytest.approx(1.0)
        assert float(balanced[p, :, :8].sum()) == pytest.approx(1.5)


def test_interaction_datasets_concatenate_as_one_set(tmp_path):
    """A list of roots is one set: frames in order, indices offset per root, labels per frame kept; a root
    collected with other camera optics is refused by name."""
    from perception.affordance.train import InteractionDataset
    from perception.detector.dataset import DatasetError, dataset_hash

    a = InteractionDataset(_synthetic_dataset(tmp_path / "a"), 16)
    both = InteractionDataset([_synthetic_dataset(tmp_path / "a"), _synthetic_dataset(tmp_path / "b", frames=4)], 16)
    assert len(both) == len(a) + 4 and len(both.frames) == len(both)
    assert sorted(set(both.frame.tolist())) == list(range(10))
    for i in (0, 5):
        assert all(torch.equal(x, y) for x, y in zip(a.labels(i, 1.5, 3.0, 0.1), both.labels(i, 1.5, 3.0, 0.1)))
    assert isinstance(dataset_hash(a.manifests), str) and len(dataset_hash(both.manifests)) == 2
    cam = {"width": 16, "height": 16, "fovy_deg": 60.0, "near": 0.1, "far": 10.0}
    first = _synthetic_dataset(tmp_path / "c", config={"camera": cam})
    other = _synthetic_dataset(tmp_path / "d", config={"camera": {**cam, "fovy_deg": 40.0}})
    with pytest.raises(DatasetError, match=r"dataset=.*d: camera .* differs"):
        InteractionDataset([first, other], 16)


def test_training_fits_the_labels(tmp_path):
    """A few steps on the synthetic dataset rank PullH on the movable half above PullV and the fixed half."""
    from perception.affordance.evaluate import heatmaps
    from perception.affordance.train import AffordanceTrainConfig, InteractionDataset, train_affordance

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        root = _synthetic_dataset(tmp_path / "data")
        cfg = UNetConfig(base_channels=4, levels=2, image_size=16)
        summary = train_affordance(root, tmp_path / "run", cfg, AffordanceTrainConfig(steps=80, batch_size=2, lr=1e-2),
                                   progress=False)
        from perception.affordance.train import load_affordance

        data = InteractionDataset(root, 16)
        heat = heatmaps(load_affordance(summary["checkpoint"]), torch.stack([data.image(i) for i in range(len(data))]))
    finally:
        torch.set_num_threads(threads)
    movable_h, movable_v, fixed_h = heat[:, 0, :, 8:].mean(), heat[:, 1, :, 8:].mean(), heat[:, 0, :, :8].mean()
    assert movable_h > 0.6 and movable_h > movable_v + 0.3 and movable_h > fixed_h + 0.3, \
        (movable_h, movable_v, fixed_h)


def test_top_pixels_and_pairs_index_rows_then_cols():
    from perception.affordance.evaluate import top_pairs, top_pixels

    heat = np.zeros((2, 4, 5))
    heat[0, 1, 3], heat[1, 2, 0], heat[0, 3, 4] = 0.9, 0.8, 1.0  # (3, 4) is off the object
    on_object = np.ones((4, 5), bool)
    on_object[3, 4] = False
    assert top_pixels(heat[0], on_object, 1).tolist() == [[1, 3]]
    assert top_pairs(heat, on_object, 2).tolist() == [[0, 1, 3], [1, 2, 0]]
