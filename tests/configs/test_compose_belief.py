"""The belief and coverage stage configs compose, carry the library defaults, and refuse typos."""
from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException

from perception.belief.config import BeliefConfig
from perception.belief.coverage import CoverageConfig
from perception.detector.config import NoiseConfig
from pipeline.belief import belief_config, noise_config
import pipeline.belief_coverage  # noqa: F401,E402  (registers the coverage schema)

CONF = Path(__file__).resolve().parents[2] / "conf"


def compose_stage(name: str, *overrides: str):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(name, overrides=list(overrides))


@pytest.mark.parametrize("name", ["belief", "belief_coverage"])
def test_stage_composes_with_library_defaults_and_held_out_seeds(name):
    cfg = compose_stage(name)
    assert belief_config(cfg) == BeliefConfig() and noise_config(cfg) == NoiseConfig()
    assert cfg.object.name == "mixed" and cfg.object.seed == 100000
    assert Path(cfg.out_dir).is_absolute() and Path(cfg.checkpoint).is_absolute()


def test_coverage_defaults():
    cfg = compose_stage("belief_coverage")
    assert CoverageConfig(**cfg.coverage) == CoverageConfig() and cfg.num_objects == 10
    assert list(cfg.compare_fractions) == [0.0, 1.0]


def test_real_object_group_composes():
    cfg = compose_stage("belief", "object=partnet_mobility", "object.path=/somewhere/41083")
    assert cfg.object.source == "partnet_mobility" and cfg.out_dir.endswith("41083_seed100000")


@pytest.mark.parametrize("typo", ["belief.num_particle=3", "noise.image_sd=0.1", "view=2"])
def test_typos_in_overrides_fail(typo):
    with pytest.raises(ConfigCompositionException):
        compose_stage("belief", typo)
