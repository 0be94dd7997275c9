"""The manipulation tasks' constants: forces (N), torques (N m), lengths (m), masses (kg).

Its own module so that the domain, the controllers and the physics backend can all read it without
importing each other.
"""
from __future__ import annotations

from dataclasses import dataclass

from planning.core.pomdp import validate_horizon

TASKS = ("shelf", "open_drawer", "open_door")
BACKENDS = ("kinematic", "physics")
GRAVITY = 9.81


@dataclass(frozen=True)
class ManipulationConfig:
    """Task and controller constants of the manipulation domains (forces N, lengths m)."""

    task: str = "open_drawer"
    """shelf / open_drawer / open_door."""
    target_link: int = 0
    """Candidate link closing the target compartment (ignored for shelf)."""
    pull_distance: float = 0.05
    """How far a pull / push drags its grasp point, m: enough to see the joint, far below base_limit."""
    pull_force: float = 15.0
    """Force limit of the hand during pulls, N: below the lightest generated cabinet's sliding friction (4.2 kg
    x 0.5 x g = 20.6 N), so a pull never drags the base. At 30 N, pulls near a door's hinge slid light
    cabinets by ~3 cm in the judge, every particle's predicted cloud missed by that much, and the update
    favoured whichever hypothesis moved most (a drawer slide on a door: the -10s of the first open_door run);
    15 N still opens generated doors by 0.14-0.28 rad and drawers by ~5 cm per pull (held at 0.5 N m)."""
    open_force: float = 300.0
    """Force limit of the Open controllers' arm, N: far above any generated cabinet's sliding friction
    (20-75 N), so a wrong trajectory drags the base; at 200 N the judge drags the same 24 of the 108 benchmark
    cases (was 150 N on a soft spring, which dragged a base past 0.1 m only 60-90 degrees off)."""
    open_stiffness: float = 10000.0
    """Stiffness of the Open controllers' arm, N/m: a stiff trajectory, not a soft spring (its lag at a 30-60 N
    friction load is 3-6 mm; the pulls keep ``DragConfig``'s 2000 N/m). The stiffest the explicit 1/240 s
    step integrates on the lightest generated door (0.12 kg, grasped at its face centre: k dt^2 / m_eff ~ 1.1;
    at 20000 N/m it alternates step to step with a growing amplitude). 8000 / 20000 N/m agree with the
    judge within a case of 10000. Unstable at the physics backend's optional 1/60 s step."""
    open_damping: float = 30.0
    """Damping of the Open controllers' arm, N s/m: 50 made that lightest door alternate step to step
    (c dt / m_eff ~ 1.3); 30 keeps it below 1."""
    open_rotational_stiffness: float = 300.0
    """Rotational stiffness of the Open controllers' grasp, N m/rad (0: a point grasp): an arm holds the handle
    and turns it with the hypothesis. With a point grasp the cabinet yawed about the handle and absorbed a
    wrong drawer trajectory (a 40-degree tilt moved the base 0.05-0.08 m, ~0.45 x the deviation); held, it
    slides by the deviation less 1-5 cm. About the grasped link's own hinge the gain is capped for the link's
    inertia (``perception.world.gripper.HINGE_STIFFNESS_STEP``). Kinematic-backend outcome agreement over the
    216 benchmark cases (drawers/doors seeds 0-6): 0.88 / 0.926 / 0.90 at 100 / 300 / 1000 N m/rad."""
    open_rotational_damping: float = 1.0
    """Rotational damping of the Open controllers' grasp, N m s/rad."""
    open_torque: float = 80.0
    """Torque limit of the Open controllers' grasp, N m (a strong arm's shoulder joint): at 20 N m the heavier
    drawers 4/5 cabinets still yawed 7-12 degrees under a tilted drawer trajectory, at 80 N m 3-6. Outcome
    agreement over the 216 benchmark cases at 20 / 40 / 80 N m: kinematic 0.912 / 0.926 / 0.926, physics
    0.940 / 0.963 / 0.954 (40 and 80 differ by two cases)."""
    hold_force: float = 0.5
    """Limit of the drive that holds each joint of the judged world still, N (drawers) / N m (doors): the
    judge's ``judge.JUDGE_SCENE.hold_force_limit``, a world constant like gravity. A pull moves a part only
    where its force beats it (``kinematics.compliant_pull``)."""
    joint_friction: float = 0.02
    """Effective friction coefficient of the judged world's joints: a pulled joint also resists with this
    times the force it bears. The world's PhysX coefficient is 0.05 (``SceneConfig.joint_friction``), but its
    effect on pulls is smaller: 15 N pulled 6.6 cm from a door's hinge (0.99 N m against the 0.5 N m hold)
    turns it 0.03 rad in the judge, 0.53 rad with the world's friction off (the frictionless model: 0.534).
    Fit on the doors seeds 0-3 pulls (15 grasps x 3 pulls x 12 links, not Table I's held-out objects): mean
    |judge - model| 0.0055 / 0.0034 / 0.0055 / 0.017 rad at 0 / 0.02 / 0.03 / 0.05."""
    hold_gravity_factor: float = 1.5
    """The world raises a joint's holding limit to this multiple of its link's largest gravity load (so a flap
    stays where it is set): ``perception.world.scene.CabinetWorld``'s rule."""
    part_density: float = 250.0
    """Density of the object's parts, kg/m^3 (the world's ``SceneConfig.density``): with ``part_thickness``
    and a link's observed face it gives the link's mass, hence a flap's weight and holding limit."""
    part_thickness: float = 0.0185
    """Thickness of a moving part behind its observed face, m: the mean of the generator's 0.012-0.025 m wall
    (``GeneratorConfig.wall``), which a front view does not see. With it the observed faces of doors seeds 0-7
    weigh 0.8-1.5x the true links (the face areas agree within 10%; the walls vary)."""
    base_mass: float = 6.5
    """Mass of the object, kg: the median of the generated cabinets at the world's 250 kg/m^3 (4.2-15.3 kg over
    drawers/doors seeds 0-3 and drawers 5); it sets the physics backend's weight on the table (was 12, a
    0.6 x 0.5 x 0.8 m cabinet, which made that backend miss drags of light cabinets)."""
    base_friction: float = 0.5
    """Sliding friction coefficient between base and table (the world's ``SceneConfig.friction``)."""
    slack: float = 0.04
    """Deviation the hand absorbs without moving the base, m. With the stiff rigid-grasp Opens the judge's base
    moves the kinematic deviation less a median 2 cm on drawers (seeds 0-3; 5 cm on the heavier seeds 4-6:
    friction lag, a few degrees of yaw); 0.04 gave the best outcome-class agreement on both sets
    (benchmarks/manipulation_backends.py; was 0.03 for the 2000 N/m Open spring, 0.01 before)."""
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
    a SAPIEN articulation, ``physics_backend``; 25-150x slower, see benchmarks/manipulation_backends.py)."""

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise ValueError(f"ManipulationConfig.task={self.task!r}, expected one of {TASKS}")
        if self.backend not in BACKENDS:
            raise ValueError(f"ManipulationConfig.backend={self.backend!r}, expected one of {BACKENDS}")
        for name in ("pull_distance", "pull_force", "open_force", "open_stiffness", "base_mass", "base_limit",
                     "keypoint_noise"):
            if not getattr(self, name) > 0:
                raise ValueError(f"ManipulationConfig.{name}={getattr(self, name)} must be > 0")
        for name in ("open_damping", "open_rotational_stiffness", "open_rotational_damping", "open_torque",
                     "hold_force", "joint_friction", "hold_gravity_factor", "part_density", "part_thickness"):
            if getattr(self, name) < 0:
                raise ValueError(f"ManipulationConfig.{name}={getattr(self, name)} must be >= 0")
        if not 0 < self.open_fraction <= 1:
            raise ValueError(f"ManipulationConfig.open_fraction={self.open_fraction} must be in (0, 1]")
        validate_horizon(self.task, self.discount, self.max_steps)

    @property
    def friction_force(self) -> float:
        """The base's sliding friction, N."""
        return self.base_friction * self.base_mass * GRAVITY
