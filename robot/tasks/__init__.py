"""The manipulation tasks by name: ``TASKS`` (in Table I's column order) and ``get_task``.

Adding a task: its file here (a ``Task``, opening with its task sheet), its line below and its
``conf/task/<name>.yaml``; ``tests/unit/test_tasks.py`` checks the three agree.
"""
from __future__ import annotations

from robot.tasks.base import Task
from robot.tasks.open_door import OPEN_DOOR
from robot.tasks.open_drawer import OPEN_DRAWER
from robot.tasks.shelf import SHELF

TASKS: dict[str, Task] = {task.name: task for task in (SHELF, OPEN_DRAWER, OPEN_DOOR)}


def register_task(task: Task) -> Task:
    """Add ``task`` to ``TASKS`` (a task defined outside this package); its name must be new."""
    if task.name in TASKS:
        raise ValueError(f"task {task.name!r} is already registered")
    TASKS[task.name] = task
    return task


def get_task(name: str) -> Task:
    """The registered task called ``name``."""
    task = TASKS.get(name)
    if task is None:
        raise ValueError(f"unknown task {name!r}; valid tasks: {', '.join(TASKS)}")
    return task


__all__ = ["TASKS", "Task", "get_task", "register_task"]
