"""The belief and coverage stages end to end in SAPIEN, on a held-out generated object and a real asset.

The detector is a randomly initialised slim model (64 px, score threshold 0) saved as a checkpoint: CI has
no trained one. It checks the machinery (M particles with every field, files written, clear errors), not
accuracy; the coverage numbers of the trained detector are in docs/results.md.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from conftest_world import REPO, real_asset, require_renderer  # noqa: E402

from perception.detector.config import DetectorConfig  # noqa: E402

pytestmark = [pytest.mark.render, pytest.mark.slow]

TINY = DetectorConfig(image_size=64, anchor_scale=4.0, fpn_channels=32, box_head_dim=64, mask_head_channels=32,
                      motion_hidden=64, rpn_batch_size=32, box_batch_size=32, score_threshold=0.0, in_channels=3)
SMALL = ["views=2", "belief.n_samples=2", "belief.num_particles=16", "noise.score_threshold=0.0",
         "camera.width=64", "camera.height=64"]


@pytest.fixture(autouse=True)
def one_torch_thread():
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory) -> Path:
    """A randomly initialised slim detector, saved the way training saves one."""
    require_renderer()
    from perception.detector.checkpoint import save_atomic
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
    assert {"object", "seed", "config_hash", "checkpoint", "views", "joint_source"} <= set(belief.meta)
    return belief


def test_belief_stage_on_a_held_out_generated_object(checkpoint, tmp_path):
    from pipeline import belief as stage

    cfg = compose("belief", f"checkpoint={checkpoint}", f"out_dir={tmp_path / 'out'}",
                  f"objects_dir={tmp_path / 'objects'}", "object=doors", *SMALL)
    assert cfg.object.seed == 100000  # held-out seeds by default
    result = stage.run(cfg)
    belief = check_belief_file(tmp_path / "out" / "belief.npz", 16)
    assert belief.meta["object"] == {"name": "doors", "source": "generated", "seed": 100000,
                                     "folder": str(tmp_path / "objects" / "doors_100000")}
    assert belief.meta["checkpoint"] == str(checkpoint)
    assert (tmp_path / "out" / "belief.png").stat().st_size > 10_000
    assert (tmp_path / "out" / "belief_config.yaml").is_file()
    assert result["particles"] == 16 and result["seconds"]["total"] > 0
    # Same config (the run directory resolves to the same checkpoint), same belief.
    again = stage.run(compose("belief", f"checkpoint={checkpoint.parent.parent}", f"out_dir={tmp_path / 'again'}",
                              f"objects_dir={tmp_path / 'objects'}", "object=doors", "draw=false", *SMALL))
    other = check_belief_file(Path(again["belief"]), 16)
    assert np.array_equal(other.axis, belief.axis) and np.array_equal(other.segments, belief.segments)
    assert other.meta["config_hash"] == belief.meta["config_hash"]  # out_dir and draw are not part of it


def test_belief_stage_on_a_real_asset(checkpoint, tmp_path):
    from pipeline import belief as stage

    folder = real_asset("24644")
    stage.run(compose("belief", f"checkpoint={checkpoint}", f"out_dir={tmp_path}", "object=partnet_mobility",
                      f"object.path={folder}", "draw=false", *SMALL))
    belief = check_belief_file(tmp_path / "belief.npz", 16)
    assert belief.meta["object"]["source"] == "partnet_mobility" and belief.meta["object"]["name"] == "24644"


def test_missing_checkpoint_and_wrong_camera_size_are_clear_errors(checkpoint, tmp_path):
    from perception.belief.config import BeliefError
    from pipeline import belief as stage

    with pytest.raises(FileNotFoundError, match="checkpoint=.*no_such.pt: no such file or training run directory"):
        stage.run(compose("belief", f"checkpoint={tmp_path / 'no_such.pt'}", f"out_dir={tmp_path}", *SMALL))
    with pytest.raises(BeliefError, match="camera.width/height=128x128 but the detector .* expects 64x64"):
        stage.run(compose("belief", f"checkpoint={checkpoint}", f"out_dir={tmp_path}", *SMALL[:-2]))


def test_camera_other_than_the_training_camera_is_refused(checkpoint, tmp_path):
    from perception.belief.config import BeliefError
    from perception.detector.checkpoint import save_atomic
    from pipeline import belief as stage

    ckpt = torch.load(checkpoint, weights_only=False) | {"camera": {"fovy_deg": 60.0, "width": 64, "height": 64}}
    other = save_atomic(ckpt, tmp_path / "fov60" / "checkpoints" / "step_0000000.pt")
    with pytest.raises(BeliefError, match="camera.fovy_deg=40.0 but the detector .* trained on 60.0 degree views"):
        stage.run(compose("belief", f"checkpoint={other}", f"out_dir={tmp_path}", *SMALL))


def test_coverage_stage_writes_coverage_json(checkpoint, tmp_path):
    from pipeline import belief_coverage

    result = belief_coverage.run(compose("belief_coverage", f"checkpoint={checkpoint}", f"out_dir={tmp_path}",
                                         f"objects_dir={tmp_path / 'objects'}", "num_objects=1", "object=drawers",
                                         "compare_fractions=[0.0]", *SMALL))
    written = json.loads((tmp_path / "coverage.json").read_text())
    summary = written["heldout"]["summary"]
    assert written["fractions"] == [0.5, 0.0] and summary["objects"] == 1 and summary["links"] >= 1
    assert set(summary["fractions"]) == {"0.5", "0.0"}
    assert summary["fractions"]["0.0"]["covered_by_geometry"] == 0.0
    link = written["heldout"]["objects"][0]["links"][0]
    assert link["type"] == "prismatic" and set(link["by_fraction"]) == {"0.5", "0.0"}
    assert result["heldout"]["summary"] == summary


def test_plan_stage_builder_keeps_the_camera_where_it_was(checkpoint, tmp_path):
    from perception.assets.generator import generate_object
    from perception.assets.layout import GeneratorConfig
    from perception.assets.loader import load_partnet_mobility
    from perception.world.camera import CameraConfig, HeadCamera
    from perception.world.scene import CabinetWorld
    from perception.world.views import sample_view
    from pipeline.belief import detector_belief_builder

    with pytest.raises(ValueError, match="needs detector_checkpoint"):
        detector_belief_builder({"detector_checkpoint": None})
    build = detector_belief_builder({"detector_checkpoint": str(checkpoint), "num_particles": 8, "belief_views": 2,
                                     "noise": {"score_threshold": 0.0}, "belief_config": {"n_samples": 2}})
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
    from perception.detector.checkpoint import save_atomic

    zoomed = save_atomic(torch.load(checkpoint, weights_only=False) | {"camera": {"fovy_deg": 40.0, "width": 64, "height": 64}},
                         tmp_path / "fov40" / "checkpoints" / "step_0000000.pt")
    build = detector_belief_builder({"detector_checkpoint": str(zoomed), "num_particles": 8, "belief_views": 2,
                                     "noise": {"score_threshold": 0.0}, "belief_config": {"n_samples": 2}})
    belief = build(world, camera, np.random.default_rng(1))
    focal = 32 / np.tan(np.deg2rad(40.0) / 2)
    assert np.allclose(belief.intrinsics[:, 1, 1], focal, rtol=1e-4), belief.intrinsics[:, 1, 1]
    assert np.allclose(belief.extrinsics[0], home) and np.allclose(camera.extrinsics(), home)
