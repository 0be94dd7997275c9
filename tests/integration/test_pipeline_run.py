"""The main job end to end on a tiny config: every stage runs, links to the one before, and is reused on a rerun.

The models are trained for a few steps only (a machinery check, not accuracy; the detector at a vanishing
learning rate, so it stays the random initialisation whose masks land on the object); it keeps every
detection (score thresholds 0) so the belief stage has candidate links to work with.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

TINY_DETECTOR = ["train.steps=2", "train.checkpoint_every=2", "train.image_every=0", "train.warmup_steps=1",
                 "train.batch_size=2", "train.lr=1e-12", "model.fpn_channels=32", "model.box_head_dim=64", "model.mask_head_channels=32",
                 "model.motion_hidden=64", "model.rpn_batch_size=32", "model.box_batch_size=32",
                 "model.score_threshold=0.0", "model.in_channels=3"]


def overrides(root: Path) -> list[str]:
    stages = {
        "render": ["object=drawers", "num_objects=2", "configs=1", "views=2", "num_shards=1"],
        "train_detector": TINY_DETECTOR,
        "render_heldout": ["object=drawers", "object.seed=100003", "num_objects=1", "configs=1", "views=1",
                           "num_shards=1"],
        "eval_detector": ["real=null", "sheet_frames=1"],
        "collect_interactions": ["object=drawers", "num_objects=1", "configs=1", "pixels=4", "num_shards=1"],
        "train_affordance": ["train.steps=2", "train.checkpoint_every=2", "train.batch_size=2"],
        "belief": ["detector.views=2", "detector.belief.n_samples=2", "detector.belief.min_detection_points=1",
                   "detector.belief.num_particles=8", "detector.noise.score_threshold=0.0", "object.seed=100003"],
        "plan": ["episodes=1", "solver.num_sims=10", "domain.max_steps=2", "draw_episodes=1"],
    }
    out = [f"out_dir={root}", "planner=pomcpow", "detector=null", "stages.belief_real=null",
           "hydra.run.dir=" + str(root / "hydra")]
    for name, values in stages.items():
        out.append(f"stages.{name}=[" + ",".join(f"'{v}'" for v in values) + "]")
    return out


@pytest.mark.render
@pytest.mark.slow
def test_pipeline_run_tiny_end_to_end(tmp_path, renderer):
    import subprocess

    repo = Path(__file__).resolve().parents[2]
    cmd = [sys.executable, "-m", "pipeline.run"] + overrides(tmp_path)
    first = subprocess.run(cmd, cwd=repo, capture_output=True, text=True, timeout=900)
    assert first.returncode == 0, first.stdout[-3000:] + first.stderr[-3000:]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert set(summary["stages"]) == {"render", "train_detector", "render_heldout", "eval_detector",
                                      "collect_interactions", "train_affordance", "belief", "plan"}
    assert set(summary["detector"]["metrics"]) == {"heldout"} and summary["detector"]["trained"]
    assert not any(r["reused"] for r in summary["stages"].values())
    assert summary["plan"]["episodes"] == 1 and any(p.endswith("episode_0.png") for p in summary["pictures"])
    assert Path(summary["report"]).is_file() and "data:image/png;base64," in Path(summary["report"]).read_text()
    plan = json.loads((Path(summary["stages"]["plan"]["out_dir"]) / "results.json").read_text())
    assert plan["belief"] == [summary["stages"]["belief"]["out_dir"]]  # the plan ran on the belief stage's files
    second = subprocess.run(cmd, cwd=repo, capture_output=True, text=True, timeout=600)
    assert second.returncode == 0, second.stderr[-3000:]
    again = json.loads((tmp_path / "summary.json").read_text())
    assert all(r["reused"] for r in again["stages"].values())


@pytest.mark.render
@pytest.mark.slow
def test_pipeline_run_plans_on_a_real_object(tmp_path, renderer, real_asset):
    """``pipeline.run objects=<real group>``: the belief stage observes the real object, the plan stage acts on it."""
    import subprocess

    repo = Path(__file__).resolve().parents[2]
    folder = real_asset("24644")
    args = overrides(tmp_path)
    args = [a.replace("'object.seed=100003'", f"'object.root={folder.parent}','object.ids=[24644]'") for a in args]
    cmd = [sys.executable, "-m", "pipeline.run", "objects=partnet_mobility"] + args
    run = subprocess.run(cmd, cwd=repo, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    summary = json.loads((tmp_path / "summary.json").read_text())
    record = json.loads((Path(summary["stages"]["plan"]["out_dir"]) / "episodes.jsonl").read_text().splitlines()[0])
    assert record["object"] == "24644"
