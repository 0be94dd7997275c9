"""The stages' shared modules: the one config hash (pinned to the values the three old hashers gave), atomic
writes, resumable episode logs, checkpoint resolution and the one schema generator."""
from __future__ import annotations

import dataclasses
import json

import pytest
from omegaconf import OmegaConf
from omegaconf.errors import ConfigAttributeError

from perception.dataset.shards import config_hash
from pipeline.files import (config_fingerprint, load_records, prepare_run_dir, resolve_checkpoint,
                            write_json_atomic)
from pipeline.run import stage_hash
from pipeline.schemas import dataclass_with_tuples, schema_of

CONFIGS = [
    {"a": 1, "b": [1, 2.5, "x"], "c": {"d": None, "e": True}},
    {"seed": 0, "episodes": 20, "progress": False, "resume": True, "paths": {"root": "/r"},
     "solver": {"name": "pomcp", "num_sims": 300}, "out_dir": "/o", "hydra": {"x": 1}},
    {"object": {"name": "drawers", "seed": 100000}, "views": 3, "belief": {"num_particles": 20, "voxel": 0.01},
     "checkpoint": "/tmp/c.pt"},
]
# (pipeline.run.stage_hash, pipeline.evaluate.config_fingerprint, perception.dataset.shards.config_hash) of
# CONFIGS, computed with the three separate hashers before they shared one: stage folders, episode logs
# and dataset manifests written before keep matching.
OLD_VALUES = [("68016a070dd9", "68016a070dd91481", "68016a070dd91481"),
              ("7c00b62672f3", "cb38c64655b90193", "3163a7bbe5e1c22a"),
              ("95fb7f122eae", "95fb7f122eae6de5", "95fb7f122eae6de5")]


@pytest.mark.parametrize("config, old", list(zip(CONFIGS, OLD_VALUES)))
def test_hashes_keep_their_old_values(config, old):
    assert (stage_hash(OmegaConf.create(config)), config_fingerprint(config), config_hash(config)) == old


def test_episode_log_resumes_its_own_config_and_drops_a_torn_line(tmp_path):
    log = tmp_path / "episodes.jsonl"
    records = [{"episode": 0, "fingerprint": "f"}, {"episode": 1, "fingerprint": "g"}]
    log.write_text("".join(json.dumps(r) + "\n" for r in records) + '{"episode": 2, "finger')
    assert list(load_records(log, "f")) == [0]
    finished = prepare_run_dir(tmp_path, OmegaConf.create({"x": 1}), "f", resume=True)
    assert list(finished) == [0] and len(log.read_text().splitlines()) == 1
    assert (tmp_path / "config.yaml").read_text() == "x: 1\n"
    assert prepare_run_dir(tmp_path, OmegaConf.create({"x": 1}), "f", resume=False) == {} and log.read_text() == ""


def test_atomic_json_leaves_no_temporary(tmp_path):
    path = write_json_atomic(tmp_path / "sub" / "r.json", {"a": [1, 2]})
    assert json.loads(path.read_text()) == {"a": [1, 2]} and [p.name for p in path.parent.iterdir()] == ["r.json"]


def test_checkpoint_resolution_names_the_model_kind(tmp_path):
    step = tmp_path / "run" / "checkpoints" / "step_0000004.pt"
    step.parent.mkdir(parents=True)
    step.write_bytes(b"")
    (step.parent / "step_0000002.pt").write_bytes(b"")
    assert resolve_checkpoint(tmp_path / "run", "detector") == step and resolve_checkpoint(step, "affordance") == step
    with pytest.raises(FileNotFoundError, match="affordance_checkpoint=.*: no such file .*train a affordance with "
                                                "`python -m pipeline.train_affordance`"):
        resolve_checkpoint(tmp_path / "none", "affordance", "affordance_checkpoint")
    with pytest.raises(FileNotFoundError, match="without checkpoints/step_.*a detector training run dir"):
        resolve_checkpoint(tmp_path, "detector")


@dataclasses.dataclass(frozen=True)
class _Library:
    required: int
    size: tuple[int, int] = (1, 3)
    rate: float = 0.5


def test_schema_generator_keeps_library_defaults_and_refuses_typos():
    schema = schema_of(_Library, "LibrarySchema", __name__, extra=(("name", str, dataclasses.field(default="x")),))
    cfg = OmegaConf.structured(schema)
    assert list(cfg) == ["name", "required", "size", "rate"] and list(cfg.size) == [1, 3]
    assert OmegaConf.is_missing(cfg, "required")
    cfg.required = 2
    values = OmegaConf.to_container(cfg)
    values.pop("name")
    assert dataclass_with_tuples(_Library, values) == _Library(2, (1, 3), 0.5)
    with pytest.raises(ConfigAttributeError):
        cfg.rat = 1.0
    with pytest.raises(ValueError, match="field called 'rate'"):
        schema_of(_Library, "Clash", extra=(("rate", float, dataclasses.field(default=0.0)),))
