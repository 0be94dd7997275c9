"""The dataset jobs' objects (perception.dataset.object_source): a real set through the ``object`` group in the
render and collect stages, the generated jobs' manifests as before, eval_affordance's check of its dataset."""
from __future__ import annotations

import json
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from perception.affordance.collect import InteractionJob, job_from_dict
from perception.assets.real_size import RealSizeConfig
from perception.dataset.render_job import RenderJob

REPO = Path(__file__).resolve().parents[2]
RENDER_KEYS = ["num_objects", "configs", "views", "open_probability", "num_shards", "seed", "object_seed", "generator",
               "folder", "scene", "camera"]
"""A generated render job's manifest config keys, in order, before real sets (so its config hash is unchanged)."""


def _compose(stage: str, overrides: list[str]):
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        return compose(stage, overrides=overrides)


@pytest.fixture
def fake_root(tmp_path) -> Path:
    """Three folders that look like PartNet-Mobility objects to the stages' checks (never loaded here)."""
    for name in ("b", "a", "c"):
        (tmp_path / "root" / name).mkdir(parents=True)
        (tmp_path / "root" / name / "mobility.urdf").write_text("")
    (tmp_path / "root" / "notes").mkdir()
    return tmp_path / "root"


def test_generated_jobs_keep_their_manifest_config():
    assert list(RenderJob().as_dict()) == RENDER_KEYS
    assert "folders" not in InteractionJob().as_dict() and "real_size" not in InteractionJob().as_dict()
    job = InteractionJob(num_objects=2)
    assert job_from_dict(json.loads(json.dumps(job.as_dict()))) == job


def test_a_real_job_round_trips_through_its_manifest_config():
    job = InteractionJob(num_objects=2, generator=None, folders=("/x/1", "/x/2"), real_size=RealSizeConfig(height=1.2))
    config = json.loads(json.dumps(job.as_dict()))
    assert config["folders"] == ["/x/1", "/x/2"] and config["real_size"]["height"] == 1.2
    assert job_from_dict(config) == job


@pytest.mark.parametrize("cls", [RenderJob, InteractionJob])
def test_a_real_job_must_be_consistent(cls):
    with pytest.raises(ValueError, match=r"num_objects=3 must equal the 2 real folders"):
        cls(num_objects=3, generator=None, folders=("/x/1", "/x/2"))
    with pytest.raises(ValueError, match="exclude a generator"):
        cls(num_objects=1, folders=("/x/1",))


@pytest.mark.parametrize("stage", ["render", "collect_interactions"])
def test_a_real_set_is_every_object_of_the_group(stage, fake_root):
    from pipeline import collect_interactions, render

    job_from_cfg = {"render": render.job_from_cfg, "collect_interactions": collect_interactions.job_from_cfg}[stage]
    common = ["object=partnet_mobility", "num_objects=7", "out_dir=/unused"]
    job = job_from_cfg(_compose(stage, common + [f"object.root={fake_root}", "num_shards=2"]))
    assert job.folders == tuple(str(fake_root / n) for n in "abc") and job.generator is None
    assert (job.num_objects, job.num_shards) == (3, 2), "the set's size, not num_objects"
    job = job_from_cfg(_compose(stage, common + [f"object.root={fake_root}", "object.ids=[c,a]", "num_shards=4"]))
    assert job.folders == (str(fake_root / "c"), str(fake_root / "a")) and job.num_shards == 2, "ids order"
    job = job_from_cfg(_compose(stage, common + [f"object.path={fake_root / 'b'}", "object.height=1.5"]))
    assert job.folders == (str(fake_root / "b"),) and job.num_shards == 1 and job.real_size.height == 1.5


def test_eval_affordance_takes_the_group_its_dataset_holds(fake_root):
    from pipeline.eval_affordance import check_dataset_objects
    from pipeline.validate import ConfigError

    real = InteractionJob(num_objects=1, generator=None, folders=(str(fake_root / "a"),)).as_dict()
    generated = json.loads(json.dumps(InteractionJob(object_seed=100000).as_dict()))
    base = ["checkpoint=/x/run/ckpt/step.pt", "dataset=/x/data"]
    check_dataset_objects(_compose("eval_affordance", base), real)  # no group: any dataset
    check_dataset_objects(_compose("eval_affordance", base + ["object=partnet_mobility",
                                                              f"object.path={fake_root / 'a'}"]), real)
    check_dataset_objects(_compose("eval_affordance", base + ["object=mixed", "object.seed=100000"]), generated)
    with pytest.raises(ConfigError, match=r"object=root: dataset=/x/data holds other objects .*folders"):
        check_dataset_objects(_compose("eval_affordance", base + ["object=partnet_mobility",
                                                                  f"object.root={fake_root}"]), real)
    with pytest.raises(ConfigError, match=r"object=mixed: .*object_seed"):
        check_dataset_objects(_compose("eval_affordance", base + ["object=mixed"]), generated)
    with pytest.raises(ConfigError, match="real_size"):
        check_dataset_objects(_compose("eval_affordance", base + ["object=partnet_mobility", "object.height=2.0",
                                                                  f"object.path={fake_root / 'a'}"]), real)
