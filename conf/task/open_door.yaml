# @package _global_
# Task sheet of robot/tasks/open_door.py (the registry, robot.tasks.TASKS, is the source of truth; a test
# checks these lines agree with it). Choosing this file, task=open_door, sets the stages' task name.
# doc: Open the target door by open_fraction of its range, then put the object behind it.
# family: doors
# target_joint: revolute
task: open_door
