"""The render stage: shards, manifest, COCO JSON, resume after a kill, a real folder and a real set through
the same stage."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

pytestmark = [pytest.mark.render, pytest.mark.slow]
REPO = Path(__file__).resolve().parents[2]


def _cfg(overrides: list[str]):
    from pipeline.render import register_schemas

    register_schemas()
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        return compose(config_name="render", overrides=overrides)


SMALL = ["num_objects=3", "num_shards=3", "configs=1", "views=2", "object=mixed"]


def test_killed_job_resumes_to_the_same_manifest(tmp_path, capsys, renderer):
    from pipeline.render import run

    first = run(_cfg(SMALL + [f"out_dir={tmp_path / 'a'}"]))
    manifest = json.loads((tmp_path / "a" / "manifest.json").read_text())
    assert manifest["complete"] and manifest["frames"] == 6 and len(manifest["shards"]) == 3
    assert first["frames"] == 6

    # Simulate a kill: shard 1 never committed (a stale temporary instead), manifest written before it.
    out = tmp_path / "b"
    run(_cfg(SMALL + [f"out_dir={out}", "shard=0"]))
    capsys.readouterr()
    run(_cfg(SMALL + [f"out_dir={out}", "shard=2", "progress=false"]))
    assert "render b" not in capsys.readouterr().err, "progress=false: no progress bar"
    stale = out / "shards" / ".shard_00001.tmp-99999"
    stale.mkdir()
    (stale / "frames.npz").write_bytes(b"half a file")
    assert not json.loads((out / "manifest.json").read_text())["complete"]
    again = run(_cfg(SMALL + [f"out_dir={out}"]))
    assert again["rendered"] == [1] and again["skipped"] == [0, 2] and not stale.exists()
    assert json.loads((out / "manifest.json").read_text()) == manifest
    for i in range(3):
        a = np.load(tmp_path / "a" / "shards" / f"shard_{i:05d}" / "frames.npz")
        b = np.load(out / "shards" / f"shard_{i:05d}" / "frames.npz")
        assert all(np.array_equal(a[k], b[k]) for k in a.files)
    with pytest.raises(ValueError, match="config_hash"):
        run(_cfg(SMALL + [f"out_dir={out}", "views=3"]))


def test_shard_content_and_coco(tmp_path, renderer):
    from pycocotools import mask as mask_utils

    from pipeline.render import run

    run(_cfg(["num_objects=1", "num_shards=1", "configs=2", "views=2", "object=drawers", "open_probability=1.0",
              f"out_dir={tmp_path}"]))
    shard = tmp_path / "shards" / "shard_00000"
    data = np.load(shard / "frames.npz")
    assert data["rgb"].shape == (4, 128, 128, 3) and data["rgb"].dtype == np.uint8
    assert data["depth"].dtype == np.float32 and data["mask"].dtype == np.int16
    frames = json.loads((shard / "annotations.json").read_text())["frames"]
    coco = json.loads((shard / "coco.json").read_text())
    assert len(coco["images"]) == 4 and {c["name"] for c in coco["categories"]} == {"drawer", "door", "lid"}
    assert any(f["links"] for f in frames), "some opened drawer is visible"
    for frame, mask in zip(frames, data["mask"]):
        for ann in frame["links"]:
            assert ann["joint_type"] == "prismatic" and ann["category"] == "drawer"
            assert ann["lower"] <= ann["value"] <= ann["upper"]
            assert np.isclose(np.linalg.norm(ann["axis_camera"]), 1.0)
            assert (mask == ann["link_index"]).sum() == ann["pixels"]
    for ann in coco["annotations"]:
        image = next(i for i, f in enumerate(frames) if f["image_id"] == ann["image_id"])
        rle = ann["segmentation"] | {"counts": ann["segmentation"]["counts"].encode()}
        decoded = mask_utils.decode(rle).astype(bool)
        link = ann["motion"]["part"]
        li = frames[image]["link_names"].index(link)
        assert np.array_equal(decoded, data["mask"][image] == li)
        assert ann["motion"]["type"] == "translation"


def test_real_folder_through_the_same_stage(tmp_path, renderer, real_asset):
    from pipeline.render import run

    folder = real_asset("24644")
    result = run(_cfg(["object=partnet_mobility", f"object.path={folder}", "views=2", "configs=1",
                       f"out_dir={tmp_path}"]))
    assert result["frames"] == 2
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["objects"] == ["24644"] and manifest["complete"], "its real-size copy, named by its id"


def test_real_set_renders_every_object_and_resumes(tmp_path, renderer, real_asset):
    from pipeline.render import run

    root = real_asset("24644").parent
    real_asset("7128")
    overrides = ["object=partnet_mobility", f"object.root={root}", "object.ids=[24644,7128]", "configs=1", "views=1",
                 "num_shards=3", "progress=false", f"out_dir={tmp_path}"]
    first = run(_cfg(overrides))
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert first["frames"] == 2 and first["rendered"] == [0, 1], "2 objects: 2 shards, not 3"
    assert manifest["objects"] == ["24644", "7128"] and manifest["complete"] and manifest["num_shards"] == 2
    for shard, name in enumerate(["24644", "7128"]):
        frames = json.loads((tmp_path / "shards" / f"shard_{shard:05d}" / "annotations.json").read_text())["frames"]
        folder = Path(frames[0]["object_folder"])
        assert frames[0]["object"] == name and folder.parent == tmp_path / "objects" / "real"
        assert json.loads((folder / "strug.json").read_text())["on_floor"], "the real-size copy stands on the floor"
    again = run(_cfg(overrides))
    assert again["rendered"] == [] and again["skipped"] == [0, 1] and again["frames"] == 0
    assert json.loads((tmp_path / "manifest.json").read_text()) == manifest


def test_override_typo_fails_clearly():
    with pytest.raises(Exception, match="viewz"):
        _cfg(["viewz=3"])
