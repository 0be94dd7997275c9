"""The task registry (robot/tasks/), its config group (conf/task/) and the tasks' own rules agree; tasks are found
by name only through the registry."""
from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import MissingConfigException

import pipeline.plan  # noqa: F401  (registers the plan schema in the ConfigStore)
import pipeline.run  # noqa: F401  (registers the run schema in the ConfigStore)
from pipeline.table import DOMAIN_ORDER
from robot.config import ManipulationConfig
from robot.domain import ManipulationPOMDP
from robot.tasks import TASKS, Task, get_task, register_task

CONF = Path(__file__).resolve().parents[2] / "conf"


def compose_stage(stage: str, *overrides: str):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(stage, overrides=list(overrides))


def sheet_lines(name: str) -> dict[str, str]:
    """The ``# key: value`` comment lines of conf/task/<name>.yaml."""
    lines = (CONF / "task" / f"{name}.yaml").read_text().splitlines()
    pairs = (line[2:].split(": ", 1) for line in lines if line.startswith("# ") and ": " in line)
    return {key: value for key, value in pairs}


def test_registry_order_is_table_order():
    assert tuple(TASKS) == ("shelf", "open_drawer", "open_door")
    assert DOMAIN_ORDER[-3:] == tuple(TASKS)


def test_every_task_has_exactly_one_config_file():
    assert {p.stem for p in (CONF / "task").glob("*.yaml")} == set(TASKS)


@pytest.mark.parametrize("name", list(TASKS))
def test_task_config_agrees_with_registry(name):
    task = get_task(name)
    assert task.name == name
    assert compose_stage("plan", f"task={name}").task == name
    assert compose_stage("run", f"task={name}").task == name
    sheet = sheet_lines(name)
    assert sheet["doc"] == task.doc
    assert sheet["family"] == task.family
    assert sheet["target_joint"] == (task.target_joint or "none")


def test_default_task_is_open_drawer():
    assert compose_stage("plan").task == compose_stage("run").task == ManipulationConfig().task == "open_drawer"


@pytest.mark.parametrize("stage", ["plan", "run"])
def test_unknown_task_fails_at_compose_time_with_the_valid_names(stage):
    with pytest.raises(MissingConfigException) as err:
        compose_stage(stage, "task=open_lid")
    assert all(name in str(err.value) for name in TASKS)


def test_unknown_task_fails_in_the_library_with_the_valid_names():
    with pytest.raises(ValueError, match="open_lid.*shelf, open_drawer, open_door"):
        get_task("open_lid")
    with pytest.raises(ValueError, match="open_lid.*'shelf', 'open_drawer', 'open_door'"):
        ManipulationConfig(task="open_lid")


def test_task_fields_are_checked():
    with pytest.raises(ValueError, match="target_joint='spherical'"):
        Task("open_ball", "mixed", "spherical", "a ball joint")
    with pytest.raises(ValueError, match="already registered"):
        register_task(Task("shelf", "mixed", None, "a second shelf"))


def test_success_rule_is_the_tasks(cabinet_belief):
    shelf = ManipulationPOMDP(cabinet_belief(), ManipulationConfig(task="shelf", target_link=5))
    assert not shelf.task.has_target and shelf.target_open(shelf.initial_state(0))  # no target link needed
    drawer = ManipulationPOMDP(cabinet_belief(), ManipulationConfig(task="open_drawer", target_link=0))
    assert drawer.task.has_target and not drawer.target_open(drawer.initial_state(0))
    i, q, held, base, done = drawer.initial_state(0)
    assert drawer.target_open((i, (0.3 * 0.6, q[1]), held, base, done))  # open by open_fraction of 0.3 m
    with pytest.raises(ValueError, match="target_link=5"):
        ManipulationPOMDP(cabinet_belief(), ManipulationConfig(task="open_drawer", target_link=5))


@pytest.fixture
def half_open_drawer():
    """A task defined here, not in robot/tasks/: its drawer counts as open at half the domain's fraction."""

    class HalfOpenDrawer(Task):
        def target_open(self, position, lower, upper, open_fraction):
            return super().target_open(position, lower, upper, open_fraction / 2)

    task = register_task(HalfOpenDrawer("half_open_drawer", "drawers", "prismatic", "Open a drawer halfway."))
    yield task
    del TASKS[task.name]


def test_a_registered_task_is_found_and_used(cabinet_belief, half_open_drawer):
    assert get_task("half_open_drawer") is half_open_drawer
    domain = ManipulationPOMDP(cabinet_belief(), ManipulationConfig(task="half_open_drawer", target_link=0))
    assert domain.task is half_open_drawer and domain.info.name == "half_open_drawer"
    i, q, held, base, done = domain.initial_state(0)
    assert domain.target_open((i, (0.3 * 0.3, q[1]), held, base, done))
    assert not domain.target_open((i, (0.3 * 0.29, q[1]), held, base, done))
