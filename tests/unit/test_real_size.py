"""Real objects at real-world size (perception.assets.real_size), knob limits, the targets a task may take,
and why an episode was lost (robot.episode.loss_reason)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from perception.assets.loader import PLACEMENT_NAME, load_partnet_mobility
from perception.assets.real_size import CATEGORY_HEIGHTS, RealSizeConfig, prepare_real_object, rest_bounds
from robot.episode import loss_reason


def test_a_real_size_copy_scales_the_object_to_its_category_height(real_asset, tmp_path):
    source = load_partnet_mobility(real_asset("24644"))  # a desk (Table) with one drawer
    folder = prepare_real_object(real_asset("24644"), tmp_path)
    desc = load_partnet_mobility(folder)
    lo, hi = rest_bounds(desc)
    assert hi[2] - lo[2] == pytest.approx(CATEGORY_HEIGHTS["Table"], rel=1e-6)
    scale = desc.placement.scale
    assert desc.placement.on_floor and desc.placement.mass == 6.5 and desc.placement.source == real_asset("24644")
    (drawer,), (original,) = desc.target_joints("prismatic"), source.target_joints("prismatic")
    assert drawer.upper == pytest.approx(original.upper * scale)  # slider travel in metres now
    assert np.allclose(desc.joints[0].origin[:3, 3], source.joints[0].origin[:3, 3] * scale)
    assert desc.name == "24644" and json.loads((folder / PLACEMENT_NAME).read_text())["scale"] == scale
    assert prepare_real_object(real_asset("24644"), tmp_path) == folder  # made once
    other = prepare_real_object(real_asset("24644"), tmp_path, RealSizeConfig(height=1.5))
    assert other != folder and load_partnet_mobility(other).placement.scale == pytest.approx(2 * scale)


def test_bad_sizes_are_refused():
    with pytest.raises(ValueError, match="height=0"):
        RealSizeConfig(height=0)
    with pytest.raises(ValueError, match="mass=-1"):
        RealSizeConfig(mass=-1)


def test_knobs_get_one_turn_and_no_task_targets_knobs_buttons_or_racks(real_asset):
    oven = load_partnet_mobility(real_asset("101943"))
    knobs = [j for j in oven.movable_joints if j.type == "continuous"]
    assert len(knobs) == 7 and all(j.lower == 0.0 and j.upper == pytest.approx(2 * math.pi) for j in knobs)
    assert [oven.link(j.child).semantic for j in oven.target_joints("revolute")] == ["door"]
    dishwasher = load_partnet_mobility(real_asset("12428"))  # four push buttons are its prismatic joints
    assert dishwasher.target_joints("prismatic") == () and len(dishwasher.target_joints("revolute")) == 1
    racks = load_partnet_mobility(real_asset("11826"))
    assert racks.target_joints("prismatic") == ()


@pytest.mark.parametrize("actions, success, dragged, target, opened, reason", [
    ([("PullH:0", 0.5, 0.5), ("OpenDrawer:0", 0.2), ("Pick",), ("Place",)], True, False, 0, True, None),
    ([("OpenDoor:1", 0.3)], False, True, 1, False, "drag"),
    ([("OpenDrawer:0", 0.2)] * 10, False, False, 0, True, "opened_not_placed"),
    ([("OpenDrawer:0", 0.2)] + [("PullH:0", 0.5, 0.5)] * 9, False, False, 0, False, "wrong_open"),
    ([("OpenDrawer:1", 0.2)] + [("PullH:0", 0.5, 0.5)] * 9, False, False, 0, False, "no_open_tried"),
    ([("Pick",)] * 10, False, False, None, False, "out_of_steps"),
])
def test_loss_reason(actions, success, dragged, target, opened, reason):
    assert loss_reason(actions, success, dragged, target, opened) == reason
