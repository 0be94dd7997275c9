"""The furniture object group (conf/object/furniture.yaml) through the render stage with random lighting:
every movable link of the object shows in the frame's link mask and annotations."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

pytestmark = [pytest.mark.render]
REPO = Path(__file__).resolve().parents[2]


def _cfg(overrides: list[str]):
    from pipeline.render import register_schemas

    register_schemas()
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        return compose(config_name="render", overrides=overrides)


@pytest.mark.parametrize("object_seed", [3, 1])  # a table with 2 drawers; a framed cabinet on legs
def test_furniture_frame_masks_every_movable_link(tmp_path, renderer, object_seed):
    from pipeline.render import run

    run(_cfg(["object=furniture", f"object.seed={object_seed}", "num_objects=1", "num_shards=1", "configs=1",
              "views=1", "open_probability=0.0", "lighting=random", "progress=false", f"out_dir={tmp_path}"]))
    shard = tmp_path / "shards" / "shard_00000"
    frame = json.loads((shard / "annotations.json").read_text())["frames"][0]
    mask = np.load(shard / "frames.npz")["mask"][0]
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["config"]["lighting"] == "random" and manifest["config"]["generator"]["families"]
    folder = Path(frame["object_folder"])
    movable = {line.split()[0] for line in (folder / "semantics.txt").read_text().splitlines()
               if not line.endswith("furniture_body")}
    seen = {ann["link"] for ann in frame["links"] if ann["pixels"] > 0}
    assert movable and seen == movable, (movable, seen)
    for ann in frame["links"]:
        assert (mask == ann["link_index"]).sum() == ann["pixels"]
