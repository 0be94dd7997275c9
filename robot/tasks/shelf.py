"""Shelf: put the object into an open compartment.

Task sheet (state, actions, observations, reward: ``robot.domain``)
----------
- Object: a generated ``mixed`` furniture (open compartments, drawers and doors).
- Target: none; the compartment is open, so ``target_link`` is ignored and no link has to move.
- Success: Place while holding the object; the planner only has to Pick, Place and not drag the base.
"""
from robot.tasks.base import Task

SHELF = Task(name="shelf", family="mixed", target_joint=None,
             doc="Put the object into an open compartment (Place succeeds whenever the object is held).")
