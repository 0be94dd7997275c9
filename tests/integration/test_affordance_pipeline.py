"""Pull labeller in the SAPIEN world, and the collect -> train -> eval stages on a tiny job."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

pytestmark = [pytest.mark.render, pytest.mark.slow]
REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def one_torch_thread():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def drawer_world(tmp_path_factory, renderer, generated):
    from perception.assets.loader import load_partnet_mobility
    from perception.world.scene import CabinetWorld

    desc = load_partnet_mobility(generated(tmp_path_factory.mktemp("aff_obj"), "drawers", seed=0))
    return CabinetWorld(desc)


def _drawer_front(world):
    from perception.assets.kinematics import joint_axes

    joint = world.desc.movable_joints[0]
    _, axis = joint_axes(world.desc, world.get_joint_positions(), world.base_pose())[joint.name]
    lo, hi = world.links[joint.child].compute_global_aabb_tight()
    return joint.child, np.array([lo[0], (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2]), axis


def test_pull_along_a_drawer_axis_succeeds(drawer_world):
    from perception.affordance.interactions import execute_pull

    link, point, axis = _drawer_front(drawer_world)
    q = drawer_world.get_joint_positions()
    result = execute_pull(drawer_world, link, point, axis)
    assert result.success and result.movable and result.joint_change > 0.05 and result.cosine > 0.9
    assert np.array_equal(drawer_world.get_joint_positions(), q), "the state is restored after a pull"


def test_pull_on_a_fixed_body_fails(drawer_world):
    from perception.affordance.interactions import execute_pull

    _, point, axis = _drawer_front(drawer_world)
    base = drawer_world.desc.links[0].name
    result = execute_pull(drawer_world, base, point, axis)
    assert not result.success and not result.movable


def test_pull_across_a_drawer_fails(drawer_world):
    from perception.affordance.interactions import execute_pull

    link, point, _ = _drawer_front(drawer_world)
    assert not execute_pull(drawer_world, link, point, np.array([0.0, 0.0, -1.0])).success


def test_collect_train_eval_stages(tmp_path, renderer):
    from hydra import compose, initialize_config_dir

    from perception.affordance.evaluate import heatmaps
    from perception.affordance.interactions import PRIMITIVES
    from perception.affordance.train import InteractionDataset, load_affordance
    from pipeline import collect_interactions, eval_affordance, train_affordance

    common = ["num_objects=1", "configs=1", "pixels=3", "num_shards=1", "object=drawers", "camera.width=32",
              "camera.height=32", "open_probability=0.0"]
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        collected = collect_interactions.run(compose(config_name="collect_interactions",
                                                     overrides=common + [f"out_dir={tmp_path / 'data'}"]))
        assert collected["interactions"] == 6
        again = collect_interactions.run(compose(config_name="collect_interactions",
                                                 overrides=common + [f"out_dir={tmp_path / 'data'}"]))
        assert again["collected"] == [] and again["interactions"] == 0, "a rerun resumes (nothing left)"
        model = ["model.base_channels=4", "model.levels=3", "model.image_size=32"]
        summary = train_affordance.run(compose(config_name="train_affordance", overrides=model + [
            f"dataset={tmp_path / 'data'}", f"out_dir={tmp_path / 'run'}", "train.steps=2", "train.batch_size=1",
            "progress=false"]))
        ecfg = compose(config_name="eval_affordance", overrides=[
            f"checkpoint={summary['checkpoint']}", f"dataset={tmp_path / 'data'}", "heatmap_frames=1",
            "progress=false"])
        results = eval_affordance.run(ecfg)
    metrics = json.loads((Path(ecfg.out_dir) / "metrics.json").read_text())
    assert {"top5_success", "random_success", "random_pixel_success", "pr_auc"} <= set(metrics)
    assert metrics["executed"]["primitive_top5"] == 10 and results["labels"] == 6
    assert metrics["executed"]["top5"] == metrics["executed"]["random_pixel"] == 5
    assert sum(metrics["top5_primitives"].values()) == 5
    assert {"top5_success", "random_success"} <= set(metrics["per_primitive_mean"])
    assert metrics["label_agreement"] == 1.0, "re-executing the stored interactions reproduces their labels"
    pulls = json.loads((Path(ecfg.out_dir) / "pulls.json").read_text())
    assert sum(q["kind"] == "primitive_top" for q in pulls) == 10 and sum(q["kind"] == "top" for q in pulls) == 5
    assert all(q["link"] >= 0 for q in pulls if q["kind"] in ("top", "random_pixel"))
    heat = heatmaps(load_affordance(summary["checkpoint"]), InteractionDataset(tmp_path / "data", 32).image(0)[None])[0]
    for q in (q for q in pulls if q["kind"] == "random_pixel"):  # pulled with the primitive the model prefers
        assert q["heat"] >= heat[1 - PRIMITIVES.index(q["primitive"]), q["pixel"][0], q["pixel"][1]] - 1e-6
    assert (Path(ecfg.out_dir) / "heatmap_000.png").is_file()


def test_collect_and_eval_on_a_real_object(tmp_path, renderer, real_asset):
    """One real object (its real-size copy, on the floor) through collect, and eval replaying its views;
    eval's ``object`` group must name the dataset's objects."""
    from hydra import compose, initialize_config_dir

    from pipeline import collect_interactions, eval_affordance, train_affordance
    from pipeline.validate import ConfigError

    real = ["object=partnet_mobility", f"object.path={real_asset('24644')}"]
    common = real + ["configs=1", "pixels=2", "camera.width=32", "camera.height=32", "open_probability=1.0"]
    data = tmp_path / "data"
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        collected = collect_interactions.run(compose(config_name="collect_interactions",
                                                     overrides=common + [f"out_dir={data}", "progress=false"]))
        manifest = collected["manifest"]
        assert collected["interactions"] == 4 and manifest["objects"] == ["24644"] and manifest["num_shards"] == 1
        assert [p.name.split("-")[0] for p in (data / "objects" / "real").iterdir()] == ["24644"]
        again = collect_interactions.run(compose(config_name="collect_interactions",
                                                 overrides=common + [f"out_dir={data}", "progress=false"]))
        assert again["collected"] == [] and again["interactions"] == 0
        summary = train_affordance.run(compose(config_name="train_affordance", overrides=[
            "model.base_channels=4", "model.levels=3", "model.image_size=32", f"dataset={data}",
            f"out_dir={tmp_path / 'run'}", "train.steps=1", "train.batch_size=1", "progress=false"]))
        evaluate = ["heatmap_frames=0", "progress=false", f"checkpoint={summary['checkpoint']}", f"dataset={data}"]
        with pytest.raises(ConfigError, match="object=drawers: dataset=.* holds other objects"):
            eval_affordance.run(compose(config_name="eval_affordance", overrides=evaluate + ["object=drawers"]))
        results = eval_affordance.run(compose(config_name="eval_affordance", overrides=evaluate + real))
    assert results["label_agreement"] == 1.0, "the replayed real views reproduce the stored labels"


def test_affordance_resume_is_exact(tmp_path, renderer):
    from perception.affordance.collect import InteractionJob, collect_shard
    from perception.affordance.model import UNetConfig
    from perception.affordance.train import AffordanceTrainConfig, train_affordance
    from perception.assets.layout import GeneratorConfig
    from perception.dataset.shards import update_manifest
    from perception.world.camera import CameraConfig

    job = InteractionJob(num_objects=1, configs=2, pixels=2, num_shards=1, generator=GeneratorConfig(family="drawers"),
                         camera=CameraConfig(width=32, height=32))
    collect_shard(job, 0, tmp_path / "data")
    update_manifest(tmp_path / "data", job.as_dict(), 1)
    model, cfg = UNetConfig(base_channels=4, levels=3, image_size=32), AffordanceTrainConfig(steps=4, batch_size=2,
                                                                                             checkpoint_every=2)
    full = train_affordance(tmp_path / "data", tmp_path / "run", model, cfg, progress=False)
    (tmp_path / "run" / "checkpoints" / "step_0000004.pt").unlink()
    resumed = train_affordance(tmp_path / "data", tmp_path / "run", model, cfg, progress=False)
    assert sorted(resumed["losses"]) == [3, 4] and resumed["losses"][4] == full["losses"][4]
    assert full["losses"][4] < full["losses"][1] or np.isfinite(full["losses"][4])
    state = torch.get_rng_state()
    train_affordance(tmp_path / "data", tmp_path / "run", model, cfg, progress=False)
    assert torch.equal(state, torch.get_rng_state())
