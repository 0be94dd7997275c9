"""``pipeline.run`` composes (the default, ``experiment=from_scratch``, ``experiment=run_full``), and every stage it
runs composes with its overrides (nothing runs)."""
from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

import pipeline.belief  # noqa: F401  (each import registers its stage's schema)
import pipeline.collect_interactions  # noqa: F401
import pipeline.eval_detector  # noqa: F401
import pipeline.plan  # noqa: F401
import pipeline.render  # noqa: F401
import pipeline.train_affordance  # noqa: F401
import pipeline.train_detector  # noqa: F401
from pipeline.run import CONFIGS, STAGES, active_stages, stage_hash, stage_overrides

CONF = Path(__file__).resolve().parents[2] / "conf"


def compose_stages(*run_overrides: str) -> tuple:
    """The run config and each stage's config as ``run_stage`` composes it (fake upstream folders)."""
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("run", overrides=["out_dir=/tmp/run", *run_overrides])
        names = active_stages(cfg)
        up = {name: Path(f"/tmp/run/{name}_0") for name in names}
        stages = {name: compose(CONFIGS.get(name, name), overrides=stage_overrides(cfg, name, up) + ["out_dir=/unset"])
                  for name in names}
    return cfg, stages


def test_the_default_uses_the_shipped_detector_on_held_out_generated_and_real_objects():
    cfg, s = compose_stages()
    shipped = str(CONF.parent / "checkpoints" / "detector_r18_small.pt")
    assert cfg.detector == shipped and "render" not in s and "train_detector" not in s
    assert s["eval_detector"].checkpoint == shipped and s["eval_detector"].dataset == "/tmp/run/render_heldout_0"
    assert s["render_heldout"].object.seed == 100000 and list(s["eval_detector"].real.ids) == [40147]
    assert s["belief"].detector.checkpoint == s["belief_real"].detector.checkpoint == shipped
    assert s["belief"].object.seed == 100000 and list(s["belief_real"].object.ids) == [40147]
    assert list(s["plan"].belief) == ["/tmp/run/belief_0", "/tmp/run/belief_real_0"]
    assert s["plan"].episodes == s["belief"].num_objects + len(s["belief_real"].object.ids)  # one episode a file


def test_from_scratch_trains_the_detector_in_the_run():
    cfg, s = compose_stages("experiment=from_scratch")
    assert cfg.detector is None and {"render", "train_detector"} <= set(s)
    assert s["eval_detector"].checkpoint == s["belief"].detector.checkpoint == "/tmp/run/train_detector_0"
    _, without_real = compose_stages("stages.belief_real=null")
    assert "belief_real" not in without_real and list(without_real["plan"].belief) == ["/tmp/run/belief_0"]


def test_run_full_is_the_documented_full_run_on_cuda():
    cfg, s = compose_stages("experiment=run_full")
    assert cfg.device == "cuda" and set(cfg.stages) == set(STAGES) == set(s)
    r = s["render"]
    assert (r.num_objects, r.configs, r.views, r.num_shards, r.object.name) == (1500, 2, 2, 10, "mixed")
    assert s["train_detector"].train.steps == 4500 and s["train_detector"].device == "cuda"
    assert s["train_detector"].dataset == "/tmp/run/render_0"
    c = s["collect_interactions"]
    assert (c.num_objects, c.configs, c.pixels, c.num_shards) == (120, 3, 24, 4)
    assert s["train_affordance"].train.steps == 1500 and s["train_affordance"].device == "cuda"
    b = s["belief"]
    assert (b.detector.views, b.detector.belief.num_particles, b.num_objects, b.device) == (3, 100, 20, "cuda")
    p = s["plan"]
    assert (p.episodes, p.solver.num_sims, p.device) == (20, 300, "cuda")
    assert list(p.belief) == ["/tmp/run/belief_0", "/tmp/run/belief_real_0"]
    assert s["belief_real"].object.name == "real_val" and s["render_heldout"].num_objects == 30
    assert p.episodes <= b.num_objects  # one belief file per episode


@pytest.mark.parametrize("overrides", [(), ("experiment=from_scratch",), ("experiment=run_full",),
                                       ("experiment=run_full", "task=open_door", "planner=pomcpow")])
def test_every_stage_resolves_with_its_overrides(overrides):
    _, stages = compose_stages(*overrides)
    for name, cfg in stages.items():
        assert len(stage_hash(cfg)) == 12, name  # resolves completely, as run_stage hashes it
