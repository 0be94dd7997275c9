"""Detector on tiny rendered data: the loss falls on a fixed batch, resume is exact, the stages run, bad input
fails clearly. Sizes are minimal (64 px, a slim head): this checks the machinery, not accuracy."""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from perception.detector.config import DetectorConfig, TrainConfig

pytestmark = [pytest.mark.render, pytest.mark.slow]
REPO = Path(__file__).resolve().parents[2]

TINY = DetectorConfig(image_size=64, anchor_scale=4.0, fpn_channels=32, box_head_dim=64, mask_head_channels=32,
                      motion_hidden=64, rpn_batch_size=32, box_batch_size=32)


@pytest.fixture(autouse=True)
def one_torch_thread():
    """One thread: on the 2 shared cores, 2 threads beside another busy process ran ~10x slower."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def tiny_dataset(tmp_path_factory, renderer) -> Path:
    """Two 64 px frames of one generated drawer cabinet with every drawer open."""
    from perception.assets.layout import GeneratorConfig
    from perception.dataset.render_job import RenderJob, render_shard
    from perception.dataset.shards import update_manifest
    from perception.world.camera import CameraConfig

    out = tmp_path_factory.mktemp("det_data")
    job = RenderJob(num_objects=1, configs=1, views=2, num_shards=1, open_probability=1.0,
                    generator=GeneratorConfig(family="drawers", rows=(2, 2)), camera=CameraConfig(width=64, height=64))
    render_shard(job, 0, out)
    update_manifest(out, job.as_dict(), 1)
    return out


def test_loss_falls_on_a_fixed_batch(tiny_dataset):
    from perception.detector.dataset import ShardDataset, collate
    from perception.detector.model import PartDetector

    data = ShardDataset(tiny_dataset, 64, TINY.in_channels, min_pixels=4)
    images, targets = collate([data[0], data[1]])
    assert sum(len(t["boxes"]) for t in targets) > 0
    with torch.random.fork_rng():
        torch.manual_seed(0)
        model = PartDetector(TINY).train()
        opt = torch.optim.AdamW(model.parameters(), lr=1e-3)
        losses = []
        for _ in range(8):
            loss = sum(model(images, targets).values())
            opt.zero_grad()
            loss.backward()
            opt.step()
            losses.append(loss.item())
    assert np.mean(losses[-2:]) < 0.7 * np.mean(losses[:2]), losses


def test_semantic_target_labels_each_pixel_and_is_trained(tiny_dataset):
    from perception.detector.dataset import SEMANTIC_CLASSES, ShardDataset, collate
    from perception.detector.model import PartDetector

    data = ShardDataset(tiny_dataset, 64, TINY.in_channels, min_pixels=4)
    target = data[0].target
    semantic, mask = target["semantic"].numpy(), data.mask[0]
    assert ((semantic == 0) == (mask < 0)).all(), "background is exactly the pixels off the object"
    drawer = SEMANTIC_CLASSES.index("drawer")
    for part in target["masks"].numpy().astype(bool):
        assert (semantic[part] == drawer).all()
    assert (semantic == SEMANTIC_CLASSES.index("body")).any()
    images, targets = collate([data[0], data[1]])
    with torch.random.fork_rng():
        torch.manual_seed(0)
        losses = PartDetector(TINY).train()(images, targets)
        assert losses["loss_semantic"].item() > 0 and losses["loss_boundary"].item() > 0
        plain = PartDetector(dataclasses.replace(TINY, semantic_head=False, boundary_head=False)).train()(images, targets)
        assert "loss_semantic" not in plain and "loss_boundary" not in plain
    with pytest.raises(ValueError, match="boundary_head=true is an output of the segmentation head"):
        PartDetector(dataclasses.replace(TINY, semantic_head=False))
    bare = [{k: v for k, v in t.items() if k != "semantic"} for t in targets]
    with pytest.raises(ValueError, match="needs targets with a 'semantic' map"):
        PartDetector(TINY).train()(images, bare)


def test_resume_continues_at_the_same_step_with_the_same_loss(tiny_dataset, tmp_path):
    from perception.detector.checkpoint import load_checkpoint
    from perception.detector.train import train_detector

    cfg = TrainConfig(steps=4, batch_size=2, checkpoint_every=2, warmup_steps=2, image_every=2, log_every=1,
                      min_pixels=4, seed=3, mirror=0.5)
    full = train_detector(tiny_dataset, tmp_path, TINY, cfg, progress=False)
    assert sorted(full["losses"]) == [1, 2, 3, 4]
    ckpt = load_checkpoint(tmp_path / "checkpoints" / "step_0000002.pt")
    assert ckpt["step"] == 2 and ckpt["optimizer"]["state"], "optimizer state is saved"
    from perception.detector.dataset import ShardDataset
    counts = ckpt["model"]["type_counts"]  # the training set's (category + 1, motion type) counts
    assert torch.equal(counts, ShardDataset(tiny_dataset, 64, TINY.in_channels).type_counts())
    assert counts[1, 0] > 0 and counts.sum() == counts[1, 0], "drawers only, all prismatic"
    (tmp_path / "checkpoints" / "step_0000004.pt").unlink()  # as if killed after step 2's checkpoint
    resumed = train_detector(tiny_dataset, tmp_path, TINY, cfg, progress=False)
    assert sorted(resumed["losses"]) == [3, 4]
    assert resumed["losses"][3] == full["losses"][3] and resumed["losses"][4] == full["losses"][4]
    assert list((tmp_path / "tensorboard").glob("events.out.tfevents.*"))
    # Same seed and data, fresh directory: the same losses (reproducible training).
    again = train_detector(tiny_dataset, tmp_path / "again", TINY, dataclasses.replace(cfg, steps=2), progress=False)
    assert again["losses"] == {1: full["losses"][1], 2: full["losses"][2]}
    # Global torch RNG of the caller untouched by training.
    state = torch.get_rng_state()
    train_detector(tiny_dataset, tmp_path, TINY, cfg, progress=False)
    assert torch.equal(state, torch.get_rng_state())


def test_init_from_starts_from_the_checkpoints_weights_not_its_optimizer(tiny_dataset, tmp_path):
    from perception.detector.checkpoint import load_checkpoint
    from perception.detector.train import train_detector

    cfg = TrainConfig(steps=2, batch_size=1, checkpoint_every=2, warmup_steps=1, image_every=0, min_pixels=4, seed=3)
    base = train_detector(tiny_dataset, tmp_path / "base", TINY, cfg, progress=False)
    zero_lr = dataclasses.replace(cfg, steps=1, lr=1e-12, init_from=str(tmp_path / "base"))  # a run folder: its latest
    tuned = train_detector(tiny_dataset, tmp_path / "tuned", TINY, zero_lr, progress=False)
    before, after = load_checkpoint(base["checkpoint"]), load_checkpoint(tuned["checkpoint"])
    assert after["step"] == 1 and after["identity"]["train"]["init_from"] == str(tmp_path / "base")
    for k, v in before["model"].items():  # at a vanishing learning rate the weights stay the source's
        assert torch.allclose(v.float(), after["model"][k].float(), atol=1e-6), k
    fresh = train_detector(tiny_dataset, tmp_path / "fresh", TINY, dataclasses.replace(zero_lr, init_from=None),
                           progress=False)
    fresh_w = load_checkpoint(fresh["checkpoint"])["model"]
    assert any(not torch.allclose(fresh_w[k].float(), v.float()) for k, v in before["model"].items())


def test_checkpoint_from_another_model_config_is_refused(tiny_dataset, tmp_path):
    from perception.detector.checkpoint import CheckpointError, load_detector
    from perception.detector.train import train_detector

    cfg = TrainConfig(steps=1, batch_size=1, checkpoint_every=1, image_every=0, min_pixels=4)
    summary = train_detector(tiny_dataset, tmp_path, TINY, cfg, progress=False)
    other = DetectorConfig(**(TINY.as_dict() | {"backbone": "resnet34"}))
    with pytest.raises(CheckpointError, match="model.backbone: checkpoint 'resnet18', requested 'resnet34'"):
        load_detector(summary["checkpoint"], other)
    with pytest.raises(CheckpointError, match="another model config"):
        train_detector(tiny_dataset, tmp_path, other, cfg, progress=False)


def test_wrong_image_size_is_refused(tiny_dataset):
    from perception.detector.dataset import DatasetError, ShardDataset
    from perception.detector.model import PartDetector

    with pytest.raises(DatasetError, match="images are 64x64, the model expects 128x128"):
        ShardDataset(tiny_dataset, 128)
    model = PartDetector(TINY).eval()
    with pytest.raises(ValueError, match=r"expected \(B, 4, 64, 64\)"):
        model(torch.zeros(1, 3, 96, 96))


def test_stages_train_then_eval_write_metrics(tiny_dataset, tmp_path):
    from hydra import compose, initialize_config_dir

    from pipeline import eval_detector, train_detector

    model = [f"model.{k}={v}" for k, v in TINY.as_dict().items() if k in
             ("image_size", "anchor_scale", "fpn_channels", "box_head_dim", "mask_head_channels", "motion_hidden")]
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        cfg = compose(config_name="train_detector", overrides=[
            f"dataset={tiny_dataset}", f"out_dir={tmp_path / 'run'}", "train.steps=1", "train.batch_size=1",
            "train.image_every=0", "train.min_pixels=4", "progress=false", *model])
        summary = train_detector.run(cfg)
        ecfg = compose(config_name="eval_detector", overrides=[
            f"checkpoint={summary['checkpoint']}", f"dataset={tiny_dataset}", "real=null", "min_pixels=4",
            "progress=false"])
        assert ecfg.out_dir == str(tmp_path / "run" / "eval" / "step_0000001.pt_") + tiny_dataset.name
        result = eval_detector.run(ecfg)
        # a list of splits: scored one by one and pooled (the same frames twice pool to the same mAP)
        pcfg = compose(config_name="eval_detector", overrides=[
            f"checkpoint={summary['checkpoint']}", f"dataset=[{tiny_dataset},{tiny_dataset}]", "real=null",
            "min_pixels=4", "progress=false"])
        assert pcfg.out_dir.endswith(f"step_0000001.pt_{tiny_dataset.name}+{tiny_dataset.name}")
        pooled = eval_detector.run(pcfg)
    metrics = json.loads((Path(ecfg.out_dir) / "metrics.json").read_text())
    assert metrics["heldout"] == result["heldout"] and {"PDet", "M", "MA", "MAO"} <= set(metrics["heldout"])
    assert "heldout_splits" not in metrics
    assert pooled["heldout"]["parts"] == 2 * result["heldout"]["parts"]
    assert pooled["heldout"]["PDet"] == pytest.approx(result["heldout"]["PDet"])
    assert list(pooled["heldout_splits"].values())[0] == result["heldout"]
    assert (tmp_path / "run" / "train_config.yaml").is_file()
    assert [Path(q).name for q in metrics["pictures"]] == ["predictions_heldout.png"]  # truth | detections
    assert Path(metrics["pictures"][0]).stat().st_size > 1000


def test_eval_stage_scores_a_real_set(tiny_dataset, tmp_path, real_asset):
    """``real`` (the object group): each real object's real-size copy rendered once (cached), scored and pooled."""
    from hydra import compose, initialize_config_dir

    from perception.detector.train import train_detector
    from pipeline import eval_detector

    folder = real_asset("24644")
    cfg = TrainConfig(steps=1, batch_size=1, checkpoint_every=1, image_every=0, min_pixels=4)
    summary = train_detector(tiny_dataset, tmp_path / "run", TINY, cfg, progress=False)
    overrides = [f"checkpoint={summary['checkpoint']}", f"dataset={tiny_dataset}", "min_pixels=4", "progress=false",
                 "object@real=partnet_mobility", f"real.root={folder.parent}", "real.ids=[24644]", "real_configs=1",
                 "real_views=2", f"real_dir={tmp_path / 'real'}", f"out_dir={tmp_path / 'eval'}"]
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        assert compose(config_name="eval_detector", overrides=overrides[:1]).real.name == "real_val"  # the default
        result = eval_detector.run(compose(config_name="eval_detector", overrides=overrides))
    copy = Path(result["real_set"]["folders"][0])
    assert result["real_set"]["ids"] == ["24644"] and copy.parent == tmp_path / "real" / "objects" / "real"
    assert set(result["real"]) == {"pooled", "pooled_head_only", "24644"}
    assert {"PDet", "M", "MA", "MAO"} <= set(result["real"]["24644"]) and result["real"]["24644"]["parts"] >= 1
    rendered = json.loads((tmp_path / "real" / f"{copy.name}_64px_fov60" / "manifest.json").read_text())  # data's fov
    assert rendered["frames"] == 2 and rendered["config"]["folder"] == str(copy)
    assert json.loads((tmp_path / "eval" / "metrics.json").read_text())["real"] == result["real"]


def test_predict_samples_are_seeded(tiny_dataset):
    from perception.detector.config import NoiseConfig
    from perception.detector.dataset import ShardDataset
    from perception.detector.model import PartDetector
    from perception.detector.predict import Predictor

    data = ShardDataset(tiny_dataset, 64, TINY.in_channels)
    with torch.random.fork_rng():
        torch.manual_seed(0)
        model = PartDetector(DetectorConfig(**(TINY.as_dict() | {"score_threshold": 0.0})))
    predictor = Predictor(model, np.asarray(data.frames[0]["intrinsics"]), NoiseConfig(score_threshold=0.0))
    images = torch.stack([data.image(0)])
    a = predictor.predict(images, 2, np.random.default_rng(5))
    b = predictor.predict(images, 2, np.random.default_rng(5))
    assert len(a) == 1 and len(a[0]) == 2
    for x, y in zip(a[0], b[0]):
        assert all(np.array_equal(x[k], y[k]) for k in x)
        assert np.allclose(np.linalg.norm(x["axis"], axis=1), 1.0, atol=1e-5)
    with pytest.raises(ValueError, match="expected"):
        predictor.predict(torch.zeros(1, 3, 32, 32), 1, np.random.default_rng(0))


@pytest.fixture(scope="module")
def second_dataset(tmp_path_factory, renderer) -> Path:
    """One 64 px frame of another drawer cabinet (other seeds, the same camera as ``tiny_dataset``)."""
    from perception.assets.layout import GeneratorConfig
    from perception.dataset.render_job import RenderJob, render_shard
    from perception.dataset.shards import update_manifest
    from perception.world.camera import CameraConfig

    out = tmp_path_factory.mktemp("det_data_2")
    job = RenderJob(num_objects=1, configs=1, views=1, num_shards=1, open_probability=1.0, seed=1, object_seed=1,
                    generator=GeneratorConfig(family="drawers", rows=(2, 2)), camera=CameraConfig(width=64, height=64))
    render_shard(job, 0, out)
    update_manifest(out, job.as_dict(), 1)
    return out


def test_stage_trains_on_a_list_of_datasets_as_one_set(tiny_dataset, second_dataset, tmp_path):
    """``dataset=[a,b]``: the frames concatenated, the motion-type prior over both, the out_dir names both, and
    the checkpoint's dataset list must match on resume."""
    from hydra import compose, initialize_config_dir

    from perception.checkpoint_io import CheckpointError
    from perception.detector.checkpoint import load_checkpoint
    from perception.detector.dataset import ShardDataset, TrainingSet
    from perception.detector.train import train_detector as train
    from pipeline import train_detector

    a, b = ShardDataset(tiny_dataset, 64, TINY.in_channels), ShardDataset(second_dataset, 64, TINY.in_channels)
    both = TrainingSet([tiny_dataset, second_dataset], 64, TINY.in_channels)
    assert len(both) == len(a) + len(b) == 3
    assert torch.equal(both[len(a)].image, b[0].image) and torch.equal(both.image(1), a.image(1))
    model = [f"model.{k}={v}" for k, v in TINY.as_dict().items() if k in
             ("image_size", "anchor_scale", "fpn_channels", "box_head_dim", "mask_head_channels", "motion_hidden",
              "rpn_batch_size", "box_batch_size")]
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        cfg = compose(config_name="train_detector", overrides=[
            f"dataset=[{tiny_dataset},{second_dataset}]", "train.steps=2", "train.batch_size=2", "train.warmup_steps=1",
            "train.checkpoint_every=2", "train.image_every=0", "train.min_pixels=4", "progress=false", *model])
        assert Path(cfg.out_dir).name == f"{cfg.model.name}_{tiny_dataset.name}+{second_dataset.name}_seed0"
        cfg.out_dir = str(tmp_path / "run")
        summary = train_detector.run(cfg)
    assert sorted(summary["losses"]) == [1, 2]
    ckpt = load_checkpoint(summary["checkpoint"])
    assert torch.equal(ckpt["model"]["type_counts"], a.type_counts() + b.type_counts())
    assert ckpt["datasets"] == [str(tiny_dataset), str(second_dataset)]
    assert ckpt["identity"]["dataset_hash"] == [a.manifest["config_hash"], b.manifest["config_hash"]]
    assert ckpt["camera"] == a.manifest["config"]["camera"]
    train_cfg = TrainConfig(steps=2, batch_size=2, warmup_steps=1, checkpoint_every=2, image_every=0, min_pixels=4)
    again = train([tiny_dataset, second_dataset], tmp_path / "run", TINY, train_cfg, progress=False)
    assert again["losses"] == {} and again["step"] == 2, "the same list resumes (here: already done)"
    with pytest.raises(CheckpointError, match="trained on other datasets"):
        train(tiny_dataset, tmp_path / "run", TINY, train_cfg, progress=False)


def test_datasets_that_disagree_are_refused(tiny_dataset, tmp_path):
    """Another camera's field of view, or a category the detector lacks: ``DatasetError`` naming that dataset
    (the camera before any frame is loaded, and in the stage before its out_dir is written)."""
    import shutil

    from hydra import compose, initialize_config_dir

    from perception.detector.dataset import DatasetError, TrainingSet
    from pipeline import train_detector
    from pipeline.validate import ConfigError

    wide = tmp_path / "wide"
    shutil.copytree(tiny_dataset, wide)
    manifest = json.loads((wide / "manifest.json").read_text())
    manifest["config"]["camera"]["fovy_deg"] = 75.0
    (wide / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(DatasetError, match=rf"dataset={wide}: camera .*'fovy_deg': 75.0.* differs from .* of the first"):
        TrainingSet([tiny_dataset, wide], 64)
    knob = tmp_path / "knob"
    shutil.copytree(tiny_dataset, knob)
    path = next(knob.glob("shards/*/annotations.json"))
    annotations = json.loads(path.read_text())
    annotations["frames"][0]["links"][0]["category"] = "knob"
    path.write_text(json.dumps(annotations))
    with pytest.raises(DatasetError, match=rf"dataset={knob}: frame .* annotates categories \['knob'\]"):
        TrainingSet([tiny_dataset, knob], 64)
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        cfg = compose(config_name="train_detector", overrides=[f"dataset=[{tiny_dataset},{wide}]",
                                                                f"out_dir={tmp_path / 'run'}"])
        with pytest.raises(DatasetError, match=f"dataset={wide}: camera"):
            train_detector.run(cfg)
        assert not (tmp_path / "run").exists()
        with pytest.raises((ConfigError, DatasetError), match=r"dataset=\[\]"):
            train_detector.run(compose(config_name="train_detector", overrides=["dataset=[]"]))
