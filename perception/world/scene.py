"""A SAPIEN scene: floor, a static table, and one articulated object standing on it with a FREE base (a
real-size copy of a real object, ``perception.assets.real_size``, stands on the floor with its stated mass).

The base is free (friction and mass set) so that pulling a part the wrong way drags the whole object;
the Open Drawer/Door tasks end when the base moves more than 0.1 m (``base_displacement``).
World frame: z up, metres; the object's front faces -x (PartNet-Mobility's base joint rotates the
object's +z front onto world -x), so cameras sit on the -x side.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sapien

from perception.assets.description import ObjectDescription
from perception.assets.kinematics import joint_axes
from perception.world.articulation import build_articulation


@dataclass(frozen=True)
class SceneConfig:
    """Physics and layout of the scene."""

    timestep: float = 1 / 240
    """Physics step, seconds."""
    density: float = 250.0
    """Collision-volume density of the object, kg/m^3 (real files have no inertials; their convex hulls
    overfill, so real assets use ~100)."""
    friction: float = 0.5
    """Static and dynamic friction of the object, the table and the floor."""
    joint_friction: float = 0.05
    """PhysX joint friction coefficient of every movable joint."""
    hold_stiffness: float = 1.0e4
    """Stiffness of the drive that holds each joint where it was set (N/m or N m/rad); 0 disables."""
    hold_damping: float = 50.0
    """Damping of the holding drive."""
    hold_force_limit: float = 5.0
    """Force (N) / torque (N m) limit of the holding drive; raised per joint to 1.5x the largest gravity
    load on it (flap doors), so parts stay where they are set yet yield to a pull."""
    table_size: tuple[float, float, float] = (1.0, 1.6, 0.5)
    """Table extents x, y, z (metres); grown to fit the object's footprint."""
    object_yaw: float = 0.0
    """Yaw of the object about world z, radians (0: front faces -x)."""
    render: bool = True
    """Create a render system (needed for cameras and for URDFs with visuals)."""


@dataclass(frozen=True)
class Lighting:
    """Render lights: ambient RGB and directional lights (world direction, RGB intensity); the default is
    the fixed lighting every scene had (the planner's observation model renders with it)."""

    ambient: tuple[float, float, float] = (0.4, 0.4, 0.4)
    lights: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...] = (
        ((0.5, 0.3, -1.0), (0.8, 0.8, 0.8)),)


def random_lighting(rng: np.random.Generator) -> Lighting:
    """Jittered lighting for dataset renders (domain randomisation): ambient level and tint, a key light
    from a random azimuth 25-75 degrees above the horizon with random intensity and warm/cool tint, and
    half the time a dimmer fill light."""
    def tint(level: float) -> tuple[float, float, float]:
        return tuple(float(level * v) for v in 1.0 + rng.uniform(-0.12, 0.12, 3))

    ambient = tint(float(rng.uniform(0.15, 0.55)))
    lights = []
    for level in (float(rng.uniform(0.4, 1.3)), float(rng.uniform(0.1, 0.5))):
        azimuth, elevation = rng.uniform(0, 2 * np.pi), np.deg2rad(rng.uniform(25, 75))
        direction = (-np.cos(elevation) * np.cos(azimuth), -np.cos(elevation) * np.sin(azimuth), -np.sin(elevation))
        lights.append((tuple(float(v) for v in direction), tint(level)))
    keep = 2 if rng.random() < 0.5 else 1
    return Lighting(ambient, tuple(lights[:keep]))


_RENDER_KEEPALIVE: list = []


def _render_system() -> sapien.render.RenderSystem:
    """A render system for a new scene. The first one is kept alive for the whole process: when the last
    one is freed SAPIEN drops its Vulkan context, and the next scene recompiles every pipeline (~4 s on
    lavapipe) instead of ~0.05 s."""
    if not _RENDER_KEEPALIVE:
        _RENDER_KEEPALIVE.append(sapien.render.RenderSystem(render_device()))
    return sapien.render.RenderSystem(_RENDER_KEEPALIVE[0].device)


def render_device() -> sapien.Device:
    """The device SAPIEN renders on, chosen as ManiSkill chooses it ("cuda", else "cpu"), because SAPIEN
    3.0 renders on one device per process: a scene here and a ManiSkill env must share it."""
    try:
        return sapien.Device("cuda")
    except RuntimeError:
        return sapien.Device("cpu")


def articulation_aabb(art) -> np.ndarray:
    """(2, 3) world AABB (min, max corners, metres) of every collision shape of ``art``."""
    boxes = [link.compute_global_aabb_tight() for link in art.get_links() if link.get_collision_shapes()]
    boxes = np.array(boxes)
    return np.stack([boxes[:, 0].min(0), boxes[:, 1].max(0)])


class CabinetWorld:
    """One object on a table (or the floor) in a fresh ``sapien.Scene``.

    Joint vectors are (J,) float64 in ``joint_names`` order, which is ``desc.movable_joints`` order.
    """

    def __init__(self, desc: ObjectDescription, config: SceneConfig = SceneConfig(), meshes: dict | None = None,
                 lighting: Lighting = Lighting()):
        """meshes: ``articulation.read_meshes(desc)`` where the caller already has it; lighting: the render
        lights (``random_lighting`` for randomised datasets)."""
        self.desc, self.config = desc, config
        systems = [sapien.physx.PhysxCpuSystem()] + ([_render_system()] if config.render else [])
        self.scene = sapien.Scene(systems)
        self.scene.set_timestep(config.timestep)
        material = sapien.physx.PhysxMaterial(config.friction, config.friction, 0.0)
        self.scene.add_ground(0.0, render=config.render, material=material)
        if config.render:
            self.scene.set_ambient_light(list(lighting.ambient))
            for direction, color in lighting.lights:
                self.scene.add_directional_light(list(direction), list(color), shadow=False)
        self.articulation = build_articulation(self.scene, desc, config.density, material, config.joint_friction,
                                               visuals=config.render, meshes=meshes)
        by_name = {j.name: j for j in self.articulation.get_active_joints()}
        self.joint_names = [j.name for j in desc.movable_joints]
        self._joints = [by_name[n] for n in self.joint_names]
        sapien_order = [j.name for j in self.articulation.get_active_joints()]
        self._to_sapien = np.array([self.joint_names.index(n) for n in sapien_order], dtype=int)
        self.links = {link.name: link for link in self.articulation.get_links()}
        for joint in self._joints:
            joint.set_friction(config.joint_friction)
        if desc.placement.mass is not None:
            self._set_total_mass(desc.placement.mass)
        self.table_top, self.table = self._place_on_table(material)
        self.rest_base_pose = self.base_pose()
        self.hold_limits = np.maximum(self.config.hold_force_limit, 1.5 * self._gravity_loads())
        self.set_joint_positions(self.lower)

    # --- placement ---------------------------------------------------------------------------------
    def _set_total_mass(self, mass: float) -> None:
        """Scale every link's mass and inertia so that they sum to ``mass`` kg (a real-size copy's placement)."""
        links = self.articulation.get_links()
        factor = mass / sum(link.mass for link in links)
        for link in links:
            link.set_mass(link.mass * factor)
            link.set_inertia(np.asarray(link.inertia) * factor)

    def _place_on_table(self, material) -> tuple[float, sapien.Entity | None]:
        """Stand the object centred on a table grown to its footprint (or on the floor, no table, for a
        real-size copy): returns (the supporting surface's height, m; the table)."""
        art, cfg = self.articulation, self.config
        art.set_root_pose(sapien.Pose(q=_yaw_quat(cfg.object_yaw)))
        art.set_qpos(self._sapien_vector(self.lower))  # poses are stale until qpos is set (docs/platform.md)
        lo, hi = articulation_aabb(art)
        if self.desc.placement.on_floor:
            root = art.get_root_pose()
            art.set_root_pose(sapien.Pose(root.p + np.array([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]]), root.q))
            art.set_qpos(art.get_qpos())
            return 0.0, None
        size = np.maximum(np.array(cfg.table_size), np.r_[hi[:2] - lo[:2] + 0.2, cfg.table_size[2]])
        builder = self.scene.create_actor_builder()
        half = size / 2
        pose = sapien.Pose([0.0, 0.0, half[2]])
        builder.add_box_collision(pose, half, material=material)
        if cfg.render:
            builder.add_box_visual(pose, half, material=sapien.render.RenderMaterial(base_color=[0.55, 0.4, 0.3, 1]))
        table = builder.build_static(name="table")
        shift = np.array([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, size[2] - lo[2]])
        root = art.get_root_pose()
        art.set_root_pose(sapien.Pose(root.p + shift, root.q))
        art.set_qpos(art.get_qpos())
        return float(size[2]), table

    def _gravity_loads(self) -> np.ndarray:
        """(J,) upper bound of gravity's force (N) / torque (N m) on each joint over its range of motion.

        Only the child link's own mass counts (generated and PartNet parts have no grandchildren)."""
        axes = joint_axes(self.desc, self.get_joint_positions(), self.base_pose())
        g = np.array([0.0, 0.0, -9.81])
        out = []
        for joint in self.desc.movable_joints:
            link = self.links[joint.child]
            origin, axis = axes[joint.name]
            com = (link.entity_pose * link.cmass_local_pose).p
            if joint.type == "prismatic":
                out.append(link.mass * abs(axis @ g))
            else:
                lever = np.linalg.norm(np.cross(axis, com - origin))
                out.append(link.mass * lever * np.linalg.norm(np.cross(axis, g)))
        return np.array(out)

    # --- joints ------------------------------------------------------------------------------------
    @property
    def lower(self) -> np.ndarray:
        """(J,) lower joint limits (radians or metres)."""
        return np.array([j.lower for j in self.desc.movable_joints])

    @property
    def upper(self) -> np.ndarray:
        """(J,) upper joint limits (radians or metres)."""
        return np.array([j.upper for j in self.desc.movable_joints])

    def _sapien_vector(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(q, dtype=np.float32).reshape(-1)[self._to_sapien]

    def get_joint_positions(self) -> np.ndarray:
        """(J,) current joint values in ``joint_names`` order."""
        out = np.empty(len(self.joint_names))
        out[self._to_sapien] = self.articulation.get_qpos()
        return out

    def set_joint_positions(self, q: np.ndarray, hold: bool = True) -> None:
        """Set (J,) joint values (clipped to limits), zero velocities, and hold them with the drives."""
        q = np.clip(np.asarray(q, dtype=np.float64).reshape(-1), self.lower, self.upper)
        if len(q) != len(self.joint_names):
            raise ValueError(f"{self.desc.name}: got {len(q)} joint values, expected {len(self.joint_names)}")
        self.articulation.set_qpos(self._sapien_vector(q))
        self.articulation.set_qvel(np.zeros(self.articulation.dof, dtype=np.float32))
        for joint, value, limit in zip(self._joints, q, self.hold_limits):
            stiffness = self.config.hold_stiffness if hold else 0.0
            joint.set_drive_properties(stiffness, self.config.hold_damping, float(limit), "force")
            joint.set_drive_target(float(value))

    def sample_joint_positions(self, rng: np.random.Generator, open_probability: float = 0.7) -> np.ndarray:
        """(J,) random values: each joint closed with 1 - ``open_probability``, else uniform in its limits."""
        u = rng.uniform(self.lower, self.upper)
        return np.where(rng.random(len(u)) < open_probability, u, self.lower)

    # --- poses -------------------------------------------------------------------------------------
    def base_pose(self) -> np.ndarray:
        """(4, 4) world pose of the object's root link."""
        return self.articulation.get_root_pose().to_transformation_matrix()

    def base_displacement(self) -> float:
        """Distance (metres) the base origin moved from where it was placed."""
        return float(np.linalg.norm(self.base_pose()[:3, 3] - self.rest_base_pose[:3, 3]))

    def link_poses(self) -> dict[str, np.ndarray]:
        """World pose (4, 4) of every link frame, by link name."""
        return {name: link.entity_pose.to_transformation_matrix() for name, link in self.links.items()}

    def segmentation_ids(self) -> dict[int, str]:
        """Per-entity segmentation id (camera ``Segmentation`` channel 1) -> link name."""
        return {link.entity.per_scene_id: name for name, link in self.links.items()}

    def step(self, n: int = 1) -> None:
        """Advance physics by ``n`` steps of ``config.timestep`` seconds."""
        for _ in range(n):
            self.scene.step()


def _yaw_quat(yaw: float) -> list[float]:
    return [float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2))]
