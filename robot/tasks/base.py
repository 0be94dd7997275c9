"""What a manipulation task is: the object family it is studied on, which link is its target, when Place succeeds.

The domain (``robot.domain``), the episode setup (``robot.experiment``) and the judge (``robot.judge``) read a
task only through this interface, so a new task is a new ``Task`` (or subclass) in its own file plus its line
in ``robot.tasks.TASKS``; nothing branches on task names.

Every task shares the domain's state, actions, observations and reward (``robot.domain``'s task sheet) and
the held-out objects of its family (generator seeds from ``EpisodeSetupConfig.object_seed``). A task with a
target draws it among the true links of its joint kind that some candidate link of the belief covers (none
covered: a perception miss), and Place while holding succeeds (+10, the episode ends) once that link is open
by ``open_fraction`` of its true range; dragging the base past ``base_limit`` ends the episode with -10.
"""
from __future__ import annotations

from dataclasses import dataclass

TARGET_JOINTS = ("prismatic", "revolute")


@dataclass(frozen=True)
class Task:
    """One manipulation task: put the held object into a compartment of a generated storage furniture."""

    name: str
    """Registry key and the plan / run stages' ``task=`` value."""
    family: str
    """Generated object family the task is studied on (``perception.assets.layout.FAMILY_KIND_WEIGHTS``)."""
    target_joint: str | None
    """Joint kind of the target link (prismatic / revolute); None: no target link, the compartment is open."""
    doc: str
    """One line: what the robot must do."""

    def __post_init__(self) -> None:
        if self.target_joint is not None and self.target_joint not in TARGET_JOINTS:
            raise ValueError(f"Task {self.name!r}: target_joint={self.target_joint!r}, expected None or one of "
                             f"{TARGET_JOINTS}")

    @property
    def has_target(self) -> bool:
        """Whether the compartment is behind a target link (else Place succeeds whenever the object is held)."""
        return self.target_joint is not None

    def target_open(self, position: float, lower: float, upper: float, open_fraction: float) -> bool:
        """The success rule: whether a target joint at ``position`` in its range [lower, upper] (m or rad) is
        open far enough for Place, i.e. by ``open_fraction`` of its range."""
        return position >= lower + open_fraction * (upper - lower)
