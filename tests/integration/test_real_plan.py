"""Planning on real objects: ``pipeline.plan object=<real group>`` runs judged episodes on real-size copies,
cycling over the objects with a target the task may take."""
from __future__ import annotations

import json

import pytest

from pipeline.validate import ConfigError
from tests.integration.test_belief_stage import compose

TINY = ["solver=pomcp", "solver.num_sims=10", "domain.max_steps=2", "draw_episodes=0", "progress=false"]


def _real(real_asset, *ids) -> list[str]:
    root = real_asset(str(ids[0])).parent
    return ["object=partnet_mobility", f"object.root={root}", f"object.ids=[{','.join(map(str, ids))}]"]


def test_one_judged_episode_on_a_real_object(real_asset, renderer, tmp_path):
    from pipeline import plan

    results = plan.run(compose("plan", "task=open_drawer", "episodes=1", *TINY, *_real(real_asset, 24644, 46197),
                               f"objects_dir={tmp_path / 'objects'}", f"out_dir={tmp_path / 'plan'}"))
    record = json.loads((tmp_path / "plan" / "episodes.jsonl").read_text().splitlines()[0])
    assert record["object"] == "24644"  # 46197 has no drawer: episodes cycle over 24644 only
    assert record["perception_miss"] or record["target"] == "link_0"
    assert record["loss"] in (None, "perception_miss", "drag", "opened_not_placed", "wrong_open", "no_open_tried")
    assert results["objects"] == ["24644"] and sum(results["losses"].values()) == (0 if record["success"] else 1)
    assert (tmp_path / "objects" / "real").is_dir()


def test_real_objects_without_a_target_or_generated_groups_are_refused(real_asset, renderer, tmp_path):
    from pipeline import plan

    common = [*TINY, "episodes=1", f"objects_dir={tmp_path / 'objects'}", f"out_dir={tmp_path / 'plan'}"]
    with pytest.raises(ConfigError, match="none of its objects has a link task=open_drawer may target"):
        plan.run(compose("plan", "task=open_drawer", *_real(real_asset, 46197), *common))
    with pytest.raises(ConfigError, match="object=drawers: the plan stage's generated objects"):
        plan.run(compose("plan", "object=drawers", *common))
    with pytest.raises(ConfigError, match="object.ids"):
        plan.run(compose("plan", *_real(real_asset, 24644), "object.ids=[99999999]", *common))


def test_a_drawer_behind_a_closed_door_is_no_open_drawer_target(real_asset, renderer, tmp_path):
    from perception.assets.loader import load_partnet_mobility
    from perception.assets.real_size import prepare_real_object
    from robot.experiment import shows_task_target
    from robot.tasks import get_task

    desc = load_partnet_mobility(prepare_real_object(real_asset("45213"), tmp_path))  # a base unit, 2 inner drawers
    assert len(desc.target_joints("prismatic")) == 2
    assert not shows_task_target(get_task("open_drawer"), desc) and shows_task_target(get_task("open_door"), desc)
