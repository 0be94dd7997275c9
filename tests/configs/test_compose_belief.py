"""The belief, coverage and plan stage configs compose, carry the library defaults, and refuse typos."""
from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException

from perception.belief.coverage import CoverageConfig
from perception.belief.detector_source import DetectorBeliefConfig
import pipeline.belief  # noqa: F401  (registers the belief schema)
import pipeline.belief_coverage  # noqa: F401,E402  (registers the coverage schema)
import pipeline.eval_detector  # noqa: F401  (registers the detector evaluation schema)
import pipeline.plan  # noqa: F401  (registers the plan schema)
from pipeline.schemas import detector_belief_config

CONF = Path(__file__).resolve().parents[2] / "conf"


def compose_stage(name: str, *overrides: str):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(name, overrides=list(overrides))


@pytest.mark.parametrize("name", ["belief", "belief_coverage"])
def test_stage_composes_with_library_defaults_and_held_out_seeds(name):
    cfg = compose_stage(name)
    assert detector_belief_config(cfg.detector) == DetectorBeliefConfig()
    assert cfg.object.name == "mixed" and cfg.object.seed == 100000
    assert Path(cfg.out_dir).is_absolute() and Path(cfg.detector.checkpoint).is_absolute()


def test_plan_takes_the_belief_stages_detector_settings_under_the_same_names():
    belief = compose_stage("belief", "detector.views=4", "detector.belief.num_particles=7")
    plan = compose_stage("plan", "belief=detector", "detector.views=4", "detector.belief.num_particles=7",
                         "objects_dir=/tmp/objects", "out_dir=/tmp/out")
    assert plan.belief == "detector" and set(plan.detector) == set(belief.detector)
    assert detector_belief_config(plan.detector) == detector_belief_config(belief.detector)
    assert detector_belief_config(plan.detector, plan.num_particles).belief.num_particles == plan.num_particles


def test_coverage_defaults():
    cfg = compose_stage("belief_coverage")
    assert CoverageConfig(**cfg.coverage) == CoverageConfig() and cfg.num_objects == 10
    assert list(cfg.compare_fractions) == [0.0, 1.0]


def test_real_object_group_composes():
    cfg = compose_stage("belief", "object=partnet_mobility", "object.path=/somewhere/41083")
    assert cfg.object.source == "partnet_mobility" and cfg.out_dir.endswith("41083_seed100000")
    cfg = compose_stage("belief", "object=real_val", "object.ids=[40147]")
    assert cfg.object.name == "real_val" and list(cfg.object.ids) == [40147] and cfg.object.root == cfg.paths.assets_dir


def test_a_second_real_set_mounts_as_real():
    """``object@real``: none by default in the coverage study, ``real_val`` by default in the detector evaluation
    (``real=null`` drops it); the group's name follows the mounted node's own path/root."""
    assert compose_stage("belief_coverage").real is None
    cfg = compose_stage("belief_coverage", "object@real=real_val", "real.ids=[40147,46197]")
    assert cfg.object.name == "mixed" and cfg.real.name == "real_val" and list(cfg.real.ids) == [40147, 46197]
    evaluate = compose_stage("eval_detector", "checkpoint=/runs/a/checkpoints/step_0000001.pt")
    assert evaluate.real.name == "real_val" and evaluate.real.source == "partnet_mobility"
    assert compose_stage("eval_detector", "checkpoint=/c.pt", "real=null").real is None
    one = compose_stage("eval_detector", "checkpoint=/c.pt", "object@real=partnet_mobility", "real.path=/x/41083")
    assert one.real.name == "41083" and one.real.root is None


@pytest.mark.parametrize("typo", ["detector.belief.num_particle=3", "detector.noise.image_sd=0.1", "view=2",
                                  "detector.view=2"])
def test_typos_in_overrides_fail(typo):
    with pytest.raises(ConfigCompositionException):
        compose_stage("belief", typo)
