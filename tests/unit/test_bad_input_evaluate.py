"""Bad evaluate-stage input fails before any work, with a message that names the field."""
from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import MissingConfigException

import pipeline.evaluate as evaluate
from pipeline.builders import ConfigError
from planning.domains import DOMAINS
from planning.solvers.registry import SOLVERS

REPO = Path(__file__).resolve().parents[2]


def compose_evaluate(*overrides: str):
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        return compose("evaluate", overrides=["episodes=1", "progress=false", *overrides])


def fails_before_work(tmp_path, overrides, match):
    with pytest.raises(ConfigError, match=match):
        evaluate.run(compose_evaluate(*overrides), tmp_path)
    assert not any(tmp_path.iterdir()), "nothing is written before validation passes"


@pytest.mark.parametrize("group,registry", [("domain", DOMAINS), ("solver", SOLVERS)])
def test_unknown_group_option_lists_valid_names(group, registry):
    with pytest.raises(MissingConfigException) as err:
        compose_evaluate(f"{group}=no_such_{group}")
    assert all(name in str(err.value) for name in registry)


@pytest.mark.parametrize("group,registry", [("domain", DOMAINS), ("solver", SOLVERS)])
def test_unknown_name_field_lists_valid_names(tmp_path, group, registry):
    with pytest.raises(ConfigError, match=f"unknown {group} 'bogus'") as err:
        evaluate.run(compose_evaluate(f"{group}.name=bogus"), tmp_path)
    assert all(name in str(err.value) for name in registry)


@pytest.mark.parametrize("solver", sorted(SOLVERS))
@pytest.mark.parametrize("value", ["0", "-5"])
def test_bad_num_sims_is_named(tmp_path, solver, value):
    fails_before_work(tmp_path, [f"solver={solver}", f"solver.num_sims={value}"], r"solver\.num_sims")


@pytest.mark.parametrize("solver", sorted(SOLVERS))
def test_negative_max_seconds_is_named(tmp_path, solver):
    if "max_seconds" not in compose_evaluate(f"solver={solver}").solver:
        pytest.skip(f"{solver} has no time budget")
    fails_before_work(tmp_path, [f"solver={solver}", "solver.max_seconds=-1"], r"solver\.max_seconds")


@pytest.mark.parametrize("domain", sorted(DOMAINS))
@pytest.mark.parametrize("gamma", ["0", "-0.5", "1.5"])
def test_gamma_outside_unit_interval_is_named(tmp_path, domain, gamma):
    fails_before_work(tmp_path, [f"domain={domain}", f"domain.discount={gamma}"], rf"domain={domain}: discount")


@pytest.mark.parametrize("domain", sorted(DOMAINS))
@pytest.mark.parametrize("steps", ["0", "-3"])
def test_max_steps_below_one_is_named(tmp_path, domain, steps):
    fails_before_work(tmp_path, [f"domain={domain}", f"domain.max_steps={steps}"], rf"domain={domain}: max_steps")


@pytest.mark.parametrize("override,field", [
    ("episodes=0", "episodes"), ("seed=-1", "seed"), ("updater.n_particles=0", r"updater\.n_particles"),
    ("solver.max_depth=0", "max_depth"),
])
def test_other_bad_settings_are_named(tmp_path, override, field):
    fails_before_work(tmp_path, [override], field)
