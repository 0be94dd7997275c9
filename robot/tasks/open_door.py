"""Open Door: swing a hinged door or flap open, then put the object behind it.

Task sheet (the rest as every task with a target: ``robot.tasks.base``)
----------
- Object: a generated ``doors`` furniture, hinged doors and flaps only.
- Target: a true revolute link; its range is its swing, radians.
- Success: Place while holding, the door turned by ``open_fraction`` of its swing.
"""
from robot.tasks.base import Task

OPEN_DOOR = Task(name="open_door", family="doors", target_joint="revolute",
                 doc="Open the target door by open_fraction of its range, then put the object behind it.")
