"""The manipulation tasks' constants: forces (N), torques (N m), lengths (m), masses (kg).

Its own module so that the domain, the controllers and the physics backend can all read it without
importing each other.
"""
from __future__ import annotations

from dataclasses import dataclass

from perception.config_checks import check_non_negative, check_positive
from planning.core.pomdp import validate_horizon
from robot.tasks import TASKS

BACKENDS = ("kinematic", "physics")
GRAVITY = 9.81


@dataclass(frozen=True)
class ManipulationConfig:
    """Task and controller constants of the manipulation domains (forces N, lengths m)."""

    task: str = "open_drawer"
    """A name in ``robot.tasks.TASKS`` (shelf / open_drawer / open_door)."""
    target_link: int = 0
    """Candidate link closing the target compartment (ignored by a task without target, e.g. shelf)."""
    pull_distance: float = 0.05
    """How far a pull / push drags its grasp point, m: enough to see the joint, far below base_limit."""
    pull_force: float = 15.0
    """Force limit of the hand during pulls, N: below the lightest generated cabinet's sliding friction (4.2 kg
    x 0.5 x g = 20.6 N), so a pull never drags the base, yet it still opens generated doors and drawers held
    at 0.5 N m (measured: docs/results.md, "Why the defaults are what they are")."""
    open_force: float = 300.0
    """Force limit of the Open controllers' arm, N: far above any generated cabinet's sliding friction
    (20-75 N), so a wrong trajectory drags the base (history: docs/results.md)."""
    open_stiffness: float = 10000.0
    """Stiffness of the Open controllers' arm, N/m: a stiff trajectory, not a soft spring (the pulls keep
    ``DragConfig``'s 2000 N/m); about the stiffest the explicit 1/240 s step integrates on the lightest
    generated door (k dt^2 / m_eff ~ 1.1), hence unstable at the physics backend's optional 1/60 s step
    (measured: docs/results.md)."""
    open_damping: float = 30.0
    """Damping of the Open controllers' arm, N s/m: keeps c dt / m_eff below 1 on the lightest generated door,
    so the explicit step does not alternate (docs/results.md)."""
    open_rotational_stiffness: float = 300.0
    """Rotational stiffness of the Open controllers' grasp, N m/rad (0: a point grasp): an arm holds the handle
    and turns it with the hypothesis, so the cabinet cannot yaw about the handle and absorb a wrong trajectory.
    About the grasped link's own hinge the gain is capped for the link's inertia
    (``perception.world.gripper.HINGE_STIFFNESS_STEP``). Chosen on backend agreement: docs/results.md."""
    open_rotational_damping: float = 1.0
    """Rotational damping of the Open controllers' grasp, N m s/rad."""
    open_torque: float = 80.0
    """Torque limit of the Open controllers' grasp, N m (a strong arm's shoulder joint): enough that a tilted
    drawer trajectory yaws even the heavier cabinets only a few degrees (measured: docs/results.md)."""
    hold_force: float = 0.5
    """Limit of the drive that holds each joint of the judged world still, N (drawers) / N m (doors): the
    judge's ``judge.JUDGE_SCENE.hold_force_limit``, a world constant like gravity. A pull moves a part only
    where its force beats it (``kinematics.compliant_pull``)."""
    joint_friction: float = 0.02
    """Effective friction coefficient of the judged world's joints: a pulled joint also resists with this
    times the force it bears. Below the world's PhysX coefficient (0.05, ``SceneConfig.joint_friction``)
    because PhysX's friction resists pulls less than this model's would at the same value; fit to judged
    door pulls (docs/results.md)."""
    hold_gravity_factor: float = 1.5
    """The world raises a joint's holding limit to this multiple of its link's largest gravity load (so a flap
    stays where it is set): ``perception.world.scene.CabinetWorld``'s rule."""
    part_density: float = 250.0
    """Density of the object's parts, kg/m^3 (the world's ``SceneConfig.density``): with ``part_thickness``
    and a link's observed face it gives the link's mass, hence a flap's weight and holding limit."""
    part_thickness: float = 0.0185
    """Thickness of a moving part behind its observed face, m: the mean of the generator's 0.012-0.025 m wall
    (``GeneratorConfig.wall``), which a front view does not see (checked against true link masses:
    docs/results.md)."""
    base_mass: float = 6.5
    """Mass of the object, kg: the median of the generated cabinets at the world's 250 kg/m^3; it sets the
    physics backend's weight on the table (history: docs/results.md)."""
    base_friction: float = 0.5
    """Sliding friction coefficient between base and table (the world's ``SceneConfig.friction``)."""
    slack: float = 0.04
    """Deviation the hand absorbs without moving the base, m: with the stiff rigid-grasp Opens the judge's base
    moves the kinematic deviation less a few cm (friction lag, a little yaw); the value with the best
    outcome-class agreement with the judge (benchmarks/studies/manipulation_backends.py; history: docs/results.md)."""
    base_limit: float = 0.1
    """Base motion that ends the episode with the failure reward, m (the paper's 0.1)."""
    open_fraction: float = 0.6
    """Fraction of its true range the target link must be open for Place to succeed."""
    keypoint_noise: float = 0.002
    """Std of each observed link-corner coordinate, m; also the sigma of eq. 11 in planning."""
    trajectory_points: int = 12
    """Waypoints of an Open controller's trajectory."""
    affordance_mix: float = 0.7
    """With affordance scores given, the fraction of pull grasps drawn from the heatmap (the rest uniform)."""
    discount: float = 0.95
    max_steps: int = 10
    backend: str = "kinematic"
    """Dynamics of pulls and Opens: ``kinematic`` (analytic, this module) or ``physics`` (each particle built as
    a SAPIEN articulation, ``physics_backend``; one to two orders of magnitude slower:
    benchmarks/studies/manipulation_backends.py, docs/results.md)."""

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise ValueError(f"ManipulationConfig.task={self.task!r}, expected one of {tuple(TASKS)}")
        if self.backend not in BACKENDS:
            raise ValueError(f"ManipulationConfig.backend={self.backend!r}, expected one of {BACKENDS}")
        check_positive(self, "pull_distance", "pull_force", "open_force", "open_stiffness", "base_mass", "base_limit",
                       "keypoint_noise")
        check_non_negative(self, "open_damping", "open_rotational_stiffness", "open_rotational_damping",
                           "open_torque", "hold_force", "joint_friction", "hold_gravity_factor", "part_density",
                           "part_thickness")
        if not 0 < self.open_fraction <= 1:
            raise ValueError(f"ManipulationConfig.open_fraction={self.open_fraction} must be in (0, 1]")
        validate_horizon(self.task, self.discount, self.max_steps)

    @property
    def friction_force(self) -> float:
        """The base's sliding friction, N."""
        return self.base_friction * self.base_mass * GRAVITY
