"""The belief and coverage stages end to end in SAPIEN, on held-out generated objects and real sets.

The detector is a randomly initialised slim model (64 px, score threshold 0) saved as a checkpoint: CI has
no trained one. It checks the machinery (M particles with every field, files written, clear errors), not
accuracy; the coverage numbers of the trained detector are in docs/results.md.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from perception.detector.config import DetectorConfig

pytestmark = [pytest.mark.render, pytest.mark.slow]
REPO = Path(__file__).resolve().parents[2]

TINY = DetectorConfig(image_size=64, anchor_scale=4.0, fpn_channels=32, box_head_dim=64, mask_head_channels=32,
                      motion_hidden=64, rpn_batch_size=32, box_batch_size=32, score_threshold=0.0, in_channels=3)
SMALL = ["detector.views=2", "detector.belief.n_samples=2", "detector.belief.num_particles=16",
         "detector.noise.score_threshold=0.0", "camera.width=64", "camera.height=64"]


@pytest.fixture(autouse=True)
def one_torch_thread():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory, renderer) -> Path:
    """A randomly initialised slim detector, saved the way training saves one."""
    from perception.checkpoint_io import save_atomic
    from perception.detector.model import PartDetector

    with torch.random.fork_rng():
        torch.manual_seed(0)
        model = PartDetector(TINY)
    path = tmp_path_factory.mktemp("detector") / "checkpoints" / "step_0000000.pt"
    return save_atomic({"model": model.state_dict(), "model_config": TINY.as_dict(), "step": 0}, path)


def compose(config_name: str, *overrides: str):
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        return hydra_compose(config_name=config_name, overrides=list(overrides))


def check_belief_file(path: Path, particles: int):
    from perception.belief.particles import JOINT_TYPES, KinematicBelief

    belief = KinematicBelief.load(path)
    m, k = belief.num_particles, belief.num_links
    assert m == particles and k >= 1
    assert belief.segments.shape == (k, len(belief.points)) and belief.segments.any(axis=1).all()
    assert belief.labels.shape == (k,) and belief.joint_type.shape == (m, k)
    assert belief.axis.shape == belief.origin.shape == (m, k, 3)
    assert np.allclose(np.linalg.norm(belief.axis, axis=-1), 1.0)
    assert belief.lower.shape == belief.upper.shape == belief.current.shape == (m, k)
    assert (belief.lower <= belief.current).all() and (belief.current <= belief.upper).all()
    assert set(np.unique(belief.joint_type)) <= set(range(len(JOINT_TYPES)))
    assert belief.extrinsics.shape == (2, 4, 4) and belief.image_size == (64, 64)
    assert {"object", "camera", "seed", "config_hash", "checkpoint", "views", "joint_source"} <= set(belief.meta)
    return belief


def test_belief_stage_on_a_held_out_generated_object(checkpoint, tmp_path):
    from pipeline import belief as stage

    cfg = compose("belief", f"detector.checkpoint={checkpoint}", f"out_dir={tmp_path / 'out'}",
                  f"objects_dir={tmp_path / 'objects'}", "object=doors", *SMALL)
    assert cfg.object.seed == 100000  # held-out seeds by default
    result = stage.run(cfg)
    belief = check_belief_file(tmp_path / "out" / "belief_000.npz", 16)
    assert belief.meta["object"] == {"name": "doors", "source": "generated", "seed": 100000,
                                     "folder": str(tmp_path / "objects" / "doors_100000")}
    assert belief.meta["checkpoint"] == str(checkpoint)
    assert (tmp_path / "out" / "belief_000.png").stat().st_size > 10_000
    assert (tmp_path / "out" / "belief_config.yaml").is_file()
    assert result["objects"][0]["particles"] == 16 and result["objects"][0]["seconds"]["total"] > 0
    # Same config (the run directory resolves to the same checkpoint), same belief.
    again = stage.run(compose("belief", f"detector.checkpoint={checkpoint.parent.parent}",
                              f"out_dir={tmp_path / 'again'}", f"objects_dir={tmp_path / 'objects'}", "object=doors", "draw=false", *SMALL))
    other = check_belief_file(Path(again["beliefs"][0]), 16)
    assert np.array_equal(other.axis, belief.axis) and np.array_equal(other.segments, belief.segments)
    assert other.meta["config_hash"] == belief.meta["config_hash"]  # out_dir and draw are not part of it


def test_belief_stage_on_a_real_set(checkpoint, tmp_path, real_asset):
    """A real set of 2: one belief file each, in set order, of the real-size copy the plan stage loads."""
    from perception.assets.loader import load_partnet_mobility
    from perception.belief.belief_file import load_belief_file
    from pipeline import belief as stage

    root = real_asset("24644").parent
    real_asset("46197")
    result = stage.run(compose("belief", f"detector.checkpoint={checkpoint}", f"out_dir={tmp_path / 'out'}",
                               f"objects_dir={tmp_path / 'objects'}", "object=partnet_mobility", f"object.root={root}",
                               "object.ids=[24644,46197]", "draw=false", *SMALL))
    assert [Path(b).name for b in result["beliefs"]] == ["belief_000.npz", "belief_001.npz"]
    for k, asset in enumerate(["24644", "46197"]):
        belief = check_belief_file(tmp_path / "out" / f"belief_00{k}.npz", 16)
        obj = belief.meta["object"]
        assert obj["source"] == "partnet_mobility" and obj["name"] == root.name and obj["seed"] == 100000 + k
        assert obj["id"] == asset and obj["real_folder"] == str(real_asset(asset).resolve())
        folder = Path(obj["folder"])
        assert folder.parent == tmp_path / "objects" / "real" and folder.name.startswith(f"{asset}-")
        loaded = load_belief_file(tmp_path / "out" / f"belief_00{k}.npz")
        assert loaded.object_folder == folder and load_partnet_mobility(folder).placement.on_floor


def test_missing_checkpoint_and_wrong_camera_size_are_clear_errors(checkpoint, tmp_path):
    from perception.belief.config import BeliefError
    from pipeline import belief as stage

    with pytest.raises(FileNotFoundError, match="detector.checkpoint=.*no_such.pt: no such file or training run "
                                                "directory \\(train a detector"):
        stage.run(compose("belief", f"detector.checkpoint={tmp_path / 'no_such.pt'}", f"out_dir={tmp_path}", *SMALL))
    with pytest.raises(BeliefError, match="camera.width/height=128x128 but the detector .* expects 64x64"):
        stage.run(compose("belief", f"detector.checkpoint={checkpoint}", f"out_dir={tmp_path}", *SMALL[:-2]))


def test_camera_other_than_the_training_camera_is_refused(checkpoint, tmp_path):
    from perception.belief.config import BeliefError
    from perception.checkpoint_io import save_atomic
    from pipeline import belief as stage

    ckpt = torch.load(checkpoint, weights_only=True) | {"camera": {"fovy_deg": 60.0, "width": 64, "height": 64}}
    other = save_atomic(ckpt, tmp_path / "fov60" / "checkpoints" / "step_0000000.pt")
    with pytest.raises(BeliefError, match="camera.fovy_deg=40.0 but the detector .* trained on 60.0 degree views"):
        stage.run(compose("belief", f"detector.checkpoint={other}", f"out_dir={tmp_path}", *SMALL))


def test_coverage_stage_writes_coverage_json(checkpoint, tmp_path):
    from pipeline import belief_coverage

    result = belief_coverage.run(compose("belief_coverage", f"detector.checkpoint={checkpoint}", f"out_dir={tmp_path}",
                                         f"objects_dir={tmp_path / 'objects'}", "num_objects=1", "object=drawers",
                                         "compare_fractions=[0.0]", *SMALL))
    written = json.loads((tmp_path / "coverage.json").read_text())
    summary = written["heldout"]["summary"]
    assert written["fractions"] == [0.5, 0.0] and summary["objects"] == 1 and summary["links"] >= 1
    assert set(summary["fractions"]) == {"0.5", "0.0"}
    assert summary["fractions"]["0.0"]["covered_by_geometry"] == 0.0
    link = written["heldout"]["objects"][0]["links"][0]
    assert link["type"] == "prismatic" and set(link["by_fraction"]) == {"0.5", "0.0"}
    assert result["heldout"]["summary"] == summary and "real" not in written


def test_coverage_stage_on_a_real_set(checkpoint, tmp_path, real_asset):
    """A generated part and a mounted real set (object@real) in one run, then the real set as the object group:
    the same real object, seed and record either way."""
    from pipeline import belief_coverage

    folder = real_asset("24644")
    common = [f"detector.checkpoint={checkpoint}", f"objects_dir={tmp_path / 'objects'}", "compare_fractions=[0.0]",
              *SMALL]
    both = belief_coverage.run(compose("belief_coverage", *common, f"out_dir={tmp_path / 'both'}", "num_objects=1",
                                       "object=drawers", "object@real=partnet_mobility", f"real.root={folder.parent}",
                                       "real.ids=[24644]"))
    assert both["heldout"]["summary"]["objects"] == 1 and both["real"]["summary"]["objects"] == 1
    record = both["real"]["objects"][0]
    assert record["object"] == "24644" and record["object_seed"] == 100000
    assert Path(record["folder"]).parent == tmp_path / "objects" / "real"
    assert [link["type"] for link in record["links"]] == ["prismatic"]  # its one drawer
    alone = belief_coverage.run(compose("belief_coverage", *common, f"out_dir={tmp_path / 'alone'}",
                                        "object=partnet_mobility", f"object.path={folder}"))
    assert "heldout" not in alone and alone["real"]["object"] == "24644"
    strip = lambda r: {k: v for k, v in r.items() if k != "seconds"}  # noqa: E731
    assert strip(alone["real"]["objects"][0]) == strip(record)


def test_plan_stage_builder_keeps_the_camera_where_it_was(checkpoint, tmp_path):
    from perception.assets.generator import generate_object
    from perception.assets.layout import GeneratorConfig
    from perception.assets.loader import load_partnet_mobility
    from perception.belief.config import BeliefConfig
    from perception.belief.detector_source import DetectorBelief, DetectorBeliefConfig
    from perception.detector.config import NoiseConfig
    from perception.world.camera import CameraConfig, HeadCamera
    from perception.world.scene import CabinetWorld
    from perception.world.views import sample_view

    config = DetectorBeliefConfig(views=2, belief=BeliefConfig(num_particles=8, n_samples=2),
                                  noise=NoiseConfig(score_threshold=0.0))
    build = DetectorBelief(checkpoint, config)
    world = CabinetWorld(load_partnet_mobility(generate_object(GeneratorConfig(family="drawers"), 100001, tmp_path)))
    camera = HeadCamera(world.scene, CameraConfig(width=64, height=64))
    camera.set_pose(sample_view(world, camera.config, np.random.default_rng(0)))
    home = camera.extrinsics()
    belief = build(world, camera, np.random.default_rng(1))
    assert belief.num_particles == 8 and belief.extrinsics.shape == (2, 4, 4)
    assert np.allclose(belief.extrinsics[0], home) and np.allclose(camera.extrinsics(), home)
    assert belief.meta["source"] == "detector"
    # A detector trained through the 40 degree camera views the object through such a camera (placed at the
    # execution camera's pose), and leaves the execution camera as it was.
    from perception.checkpoint_io import save_atomic

    zoomed = save_atomic(torch.load(checkpoint, weights_only=True) | {"camera": {"fovy_deg": 40.0, "width": 64, "height": 64}},
                         tmp_path / "fov40" / "checkpoints" / "step_0000000.pt")
    build = DetectorBelief(zoomed, config)
    belief = build(world, camera, np.random.default_rng(1))
    focal = 32 / np.tan(np.deg2rad(40.0) / 2)
    assert np.allclose(belief.intrinsics[:, 1, 1], focal, rtol=1e-4), belief.intrinsics[:, 1, 1]
    assert np.allclose(belief.extrinsics[0], home) and np.allclose(camera.extrinsics(), home)


def test_plan_stage_plans_on_the_belief_stages_files(checkpoint, tmp_path):
    """``pipeline.plan belief=<the belief stage's folder>``: episode 0 runs on file 0's object and particles."""
    from pipeline import belief as stage
    from pipeline import plan

    stage.run(compose("belief", f"detector.checkpoint={checkpoint}", f"out_dir={tmp_path / 'beliefs'}",
                      f"objects_dir={tmp_path / 'objects'}", "object=drawers", "draw=false", *SMALL))
    tiny = [f"belief={tmp_path / 'beliefs'}", "solver=pomcp", "solver.num_sims=10", "domain.max_steps=2",
            "draw_episodes=0", "progress=false", f"objects_dir={tmp_path / 'plan_objects'}",
            f"out_dir={tmp_path / 'plan'}"]
    results = plan.run(compose("plan", "episodes=2", *tiny))  # one file: both episodes cycle over it
    records = [json.loads(line) for line in (tmp_path / "plan" / "episodes.jsonl").read_text().splitlines()]
    assert results["belief"] == str(tmp_path / "beliefs") and results["episodes"] == 2
    for record in records:
        assert record["object"] == "drawers_100000"
        assert record["perception_miss"] or record["num_particles"] == 16
    assert not (tmp_path / "plan_objects").exists()  # the file's object, none generated
