"""Open Drawer: pull a drawer out, then put the object into it.

Task sheet (the rest as every task with a target: ``robot.tasks.base``)
----------
- Object: a generated ``drawers`` furniture, drawers only.
- Target: a true prismatic link; its range is its travel, metres.
- Success: Place while holding, the drawer out by ``open_fraction`` of its travel.
"""
from robot.tasks.base import Task

OPEN_DRAWER = Task(name="open_drawer", family="drawers", target_joint="prismatic",
                   doc="Open the target drawer by open_fraction of its range, then put the object into it.")
