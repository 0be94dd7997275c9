# @package _global_
# Task sheet of robot/tasks/shelf.py (the registry, robot.tasks.TASKS, is the source of truth; a test
# checks these lines agree with it). Choosing this file, task=shelf, sets the stages' task name.
# doc: Put the object into an open compartment (Place succeeds whenever the object is held).
# family: mixed
# target_joint: none
task: shelf
