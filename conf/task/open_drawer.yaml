# @package _global_
# Task sheet of robot/tasks/open_drawer.py (the registry, robot.tasks.TASKS, is the source of truth; a test
# checks these lines agree with it). Choosing this file, task=open_drawer, sets the stages' task name.
# doc: Open the target drawer by open_fraction of its range, then put the object into it.
# family: drawers
# target_joint: prismatic
task: open_drawer
