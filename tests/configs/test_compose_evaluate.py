"""Compose every stage config and every group option; every registry entry has a config file that composes."""
from __future__ import annotations

import dataclasses
import importlib
import importlib.util
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf

import pipeline.evaluate  # noqa: F401  (registers the schemas in the ConfigStore)
from pipeline.builders import build_experiment
from pipeline.config_schema import UPDATERS
from planning.domains import DOMAINS
from planning.solvers.registry import SOLVERS

CONF = Path(__file__).resolve().parents[2] / "conf"


def compose_evaluate(*overrides: str, hydra_node: bool = False):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose("evaluate", overrides=list(overrides), return_hydra_config=hydra_node)


def options(group: str) -> set[str]:
    return {p.stem for p in (CONF / group).glob("*.yaml")}


def test_evaluate_defaults_compose_and_resolve():
    cfg = compose_evaluate()
    resolved = OmegaConf.to_container(cfg, resolve=True)
    assert resolved["domain"]["name"] == "tiger" and resolved["solver"]["name"] == "pomcp"
    assert resolved["solver"]["num_sims"] == 1000
    assert Path(resolved["paths"]["data_dir"]).is_absolute()


def test_hydra_node_uses_project_run_dirs_and_joblib():
    cfg = compose_evaluate(hydra_node=True)
    assert cfg.hydra.job.chdir is False
    assert "joblib" in cfg.hydra.launcher._target_ and cfg.hydra.launcher.n_jobs == 2


@pytest.mark.parametrize("group,registry", [("solver", SOLVERS), ("domain", DOMAINS), ("updater", UPDATERS)])
def test_every_registry_entry_has_exactly_one_config_file(group, registry):
    assert options(group) == set(registry), f"conf/{group}/*.yaml must match the registry {sorted(registry)}"


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_solver_option_composes_with_library_defaults(name):
    cfg = compose_evaluate(f"solver={name}")
    config_cls = SOLVERS[name][1]
    composed = OmegaConf.to_container(cfg.solver)
    assert composed.pop("name") == name
    defaults = {f.name: getattr(config_cls(), f.name) for f in dataclasses.fields(config_cls)}
    assert composed == {k: list(v) if isinstance(v, tuple) else v for k, v in defaults.items()}
    assert build_experiment(cfg).solver_config == config_cls()


@pytest.mark.parametrize("name", sorted(DOMAINS))
def test_domain_option_composes_and_builds(name):
    cfg = compose_evaluate(f"domain={name}", "solver=random")
    experiment = build_experiment(cfg)
    assert experiment.domain_name == name and experiment.domain.info.name == name


@pytest.mark.parametrize("name", sorted(UPDATERS))
def test_updater_option_composes(name):
    cfg = compose_evaluate(f"updater={name}")
    assert build_experiment(cfg).updater_config == UPDATERS[name][1]()


@pytest.mark.parametrize("launcher", sorted(options("hydra/launcher") | {"submitit_local", "submitit_slurm"}))
def test_launcher_options_compose(launcher):
    """Every launcher file, and the submitit plugin's own options: the ``cluster`` extra is part of the
    project's environment (scripts/setup.sh installs ``.[dev,cluster]``), so a missing plugin fails here."""
    if launcher in ("slurm", "submitit_local", "submitit_slurm"):
        assert importlib.util.find_spec("hydra_plugins.hydra_submitit_launcher") is not None, (
            "hydra-submitit-launcher is not installed: bash scripts/setup.sh (or pip install -e '.[dev,cluster]')")
    cfg = compose_evaluate(f"hydra/launcher={launcher}", hydra_node=True)
    assert cfg.hydra.launcher._target_
    if launcher != "local":
        launcher_cfg = OmegaConf.to_container(cfg.hydra.launcher, resolve=True)
        sweep_dir = OmegaConf.to_container(cfg.hydra.sweep, resolve=True)["dir"]
        assert launcher_cfg["submitit_folder"].startswith(f"{sweep_dir}/.submitit/"), "under the sweep dir"


@pytest.mark.parametrize("override", ["domain.discont=0.9", "solver.num_sim=10", "episode=3", "updater.particles=5"])
def test_typo_in_override_fails(override):
    with pytest.raises(ConfigCompositionException):
        compose_evaluate(override)


def test_wrong_type_in_override_fails():
    with pytest.raises(ConfigCompositionException, match="num_sims"):
        compose_evaluate("solver.num_sims=many")


@pytest.mark.parametrize("stage", sorted(p.stem for p in CONF.glob("*.yaml")))
def test_every_stage_config_composes(stage):
    """Each conf/<stage>.yaml has a pipeline/<stage>.py that registers its schema, and composes."""
    importlib.import_module(f"pipeline.{stage}")
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(stage, return_hydra_config=True)
    assert cfg.hydra.job.chdir is False


@pytest.mark.parametrize("model", sorted(options("model")))
def test_every_model_option_composes_for_detector_training(model):
    importlib.import_module("pipeline.train_detector")
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("train_detector", overrides=[f"model={model}"])
    assert cfg.model
