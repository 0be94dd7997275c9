"""Build a SAPIEN articulation from an ``ObjectDescription`` (the same description that drives the
analytic forward kinematics, so the two cannot disagree about frames).

Mirrors SAPIEN 3's own URDF loader (``sapien/wrapper/urdf_loader.py``): joint frames put the joint axis
on their x axis; revolute joints with limits become ``revolute_unwrapped``. The builder calls used here
exist on both ``sapien.Scene.create_articulation_builder()`` and ManiSkill's scene builder.
"""
from __future__ import annotations

import inspect

import numpy as np
import sapien
from sapien.wrapper.articulation_builder import LinkBuilder as SapienLinkBuilder

from perception.assets.description import Geometry, Joint, ObjectDescription
from perception.world.obj_visuals import read_simple_obj, visual_shape

# SAPIEN's capsule/cylinder axis is x; URDF's cylinder axis is z.
_Z_TO_X = sapien.Pose(q=[0.7071068, 0, 0.7071068, 0])
_SAPIEN_JOINT_TYPES = {"revolute": "revolute_unwrapped", "continuous": "revolute", "prismatic": "prismatic",
                       "fixed": "fixed"}


def axis_frame(axis: np.ndarray) -> np.ndarray:
    """(4, 4) rotation whose x column is the unit ``axis`` (3,), built as SAPIEN's URDF loader does."""
    ref = np.array([0.0, 0.0, 1.0]) if abs(axis @ [1.0, 0.0, 0.0]) > 0.9 else np.array([1.0, 0.0, 0.0])
    y = np.cross(axis, ref)
    y /= np.linalg.norm(y)
    out = np.eye(4)
    out[:3, 0], out[:3, 1], out[:3, 2] = axis, y, np.cross(axis, y)
    return out


def _add_visual(builder, geom: Geometry, pose: sapien.Pose, name: str) -> None:
    if geom.kind == "mesh":
        builder.add_visual_from_file(str(geom.mesh), pose, list(geom.scale), name=name)
    elif geom.kind == "box":
        builder.add_box_visual(pose, np.array(geom.size) / 2, name=name)
    elif geom.kind == "cylinder":
        builder.add_cylinder_visual(pose * _Z_TO_X, geom.size[0], geom.size[1] / 2, name=name)
    else:
        builder.add_sphere_visual(pose, geom.size[0], name=name)


def _add_collision(builder, geom: Geometry, pose: sapien.Pose, material, density: float) -> None:
    if geom.kind == "mesh":
        # One convex hull per file, as SAPIEN's URDF loader does (PartNet parts are one part per file).
        builder.add_convex_collision_from_file(str(geom.mesh), pose, list(geom.scale), material=material, density=density)
    elif geom.kind == "box":
        builder.add_box_collision(pose, np.array(geom.size) / 2, material=material, density=density)
    elif geom.kind == "cylinder":
        builder.add_cylinder_collision(pose * _Z_TO_X, geom.size[0], geom.size[1] / 2, material=material, density=density)
    else:
        builder.add_sphere_collision(pose, geom.size[0], material=material, density=density)


def obj_hull_points(path: str) -> np.ndarray | None:
    """(N, 3) float32 face-corner vertices of a single-mesh OBJ file, in the order Assimp hands them to
    PhysX; None where the file has more than one group, object or material (Assimp may split and reorder
    those), so the caller falls back on SAPIEN's own file loader.

    Why not SAPIEN's loader: it reads each file through Assimp, whose OBJ importer zeroes a 16 MB buffer
    per file (~2 ms, most of an object's build time); cooking these points gives bit-identical hulls
    (checked on 748 generated files, and by ``tests/integration/test_render_stage.py``)."""
    verts, corners, groups = [], [], 0
    with open(path) as f:
        for line in f:
            head = line[:2]
            if head == "v ":
                verts.append(line.split()[1:4])
            elif head == "f ":
                for token in line.split()[1:]:
                    index = int(token.split("/", 1)[0])
                    if index <= 0:  # relative indices: leave them to Assimp
                        return None
                    corners.append(index - 1)
            elif line.startswith(("usemtl", "o ", "g ")):
                groups += 1
                if groups > 1:
                    return None
    if not corners:
        return None
    return np.asarray(verts, dtype=np.float32)[corners]


def _physx_link_component(link_builder, link_parent, hulls: dict[str, np.ndarray]):
    """SAPIEN's ``LinkBuilder.build_physx_component`` for a link whose collisions are all convex meshes in
    ``hulls`` (points per file): the same shapes, in the same order and with the same settings, cooked from
    the points instead of read from the files."""
    records = link_builder.collision_records
    link_builder.collision_records = []
    try:
        component = type(link_builder).build_physx_component(link_builder, link_parent)
    finally:
        link_builder.collision_records = records
    for r in records:  # as in sapien/wrapper/actor_builder.py
        shape = sapien.physx.PhysxCollisionShapeConvexMesh(hulls[r.filename], r.scale, r.material)
        shape.local_pose = r.pose
        shape.set_collision_groups(link_builder.collision_groups)
        shape.set_density(r.density)
        shape.set_patch_radius(r.patch_radius)
        shape.set_min_patch_radius(r.min_patch_radius)
        component.attach(shape)
    return component


def _use_point_hulls(link_builder, meshes: dict | None = None) -> None:
    """Cook this link's convex meshes from parsed points where every one of them parses (plain SAPIEN
    builders only: ManiSkill's builder keeps its own path). ``meshes``: files already read by
    ``read_simple_obj`` (filename -> mesh or None), whose face-corner vertices are these points."""
    records = link_builder.collision_records
    if not records or not isinstance(link_builder, SapienLinkBuilder):
        return
    if any(r.type != "convex_mesh" for r in records):
        return
    meshes = meshes or {}
    hulls = {r.filename: meshes[r.filename].vertices if meshes.get(r.filename) is not None
             else obj_hull_points(r.filename) for r in records if r.filename.lower().endswith(".obj")}
    if len(hulls) != len({r.filename for r in records}) or any(h is None for h in hulls.values()):
        return
    link_builder.build_physx_component = (
        lambda link_parent=None: _physx_link_component(link_builder, link_parent, hulls))


def _render_link_component(link_builder, meshes: dict):
    """SAPIEN's ``ActorBuilder.build_render_component`` for a link whose visuals are all files in
    ``meshes`` (parsed per file): the same shapes, order, poses, scales and names, built from arrays."""
    component = sapien.render.RenderBodyComponent()
    for r in link_builder.visual_records:
        shape = visual_shape(meshes[r.filename], r.scale)
        shape.local_pose = r.pose
        shape.name = r.name
        component.attach(shape)
    component.name = link_builder.name
    return component


def _use_array_visuals(link_builder, meshes: dict) -> None:
    """Build this link's visual meshes from parsed arrays where every one of them is a file that
    ``read_simple_obj`` reproduces exactly (generated parts); otherwise SAPIEN loads the files itself
    (real PartNet-Mobility parts with UVs and textures). Each part stays its own shape, in file order:
    merging parts per material gained nothing measurable once Assimp was out of the way, and would change
    the draw order that decides ties between coplanar faces. ``meshes`` caches what was read, by filename."""
    records = link_builder.visual_records
    if not records or not isinstance(link_builder, SapienLinkBuilder):
        return
    if any(r.type != "file" or r.material is not None for r in records):
        return
    for filename in {r.filename for r in records}:
        if filename not in meshes:
            meshes[filename] = read_simple_obj(filename) if filename.lower().endswith(".obj") else None
        if meshes[filename] is None:
            return
    link_meshes = {r.filename: meshes[r.filename] for r in records}
    link_builder.build_render_component = lambda: _render_link_component(link_builder, link_meshes)


def _set_joint(link_builder, joint: Joint, friction: float) -> None:
    axis2joint = axis_frame(joint.axis)
    limits = [] if joint.type == "fixed" else [[joint.lower, joint.upper]]
    link_builder.set_joint_properties(_SAPIEN_JOINT_TYPES[joint.type], limits, sapien.Pose(joint.origin @ axis2joint),
                                      sapien.Pose(axis2joint), friction, 0.0)


def read_meshes(desc: ObjectDescription) -> dict:
    """``read_simple_obj`` of every OBJ file of ``desc`` (filename -> mesh, or None where SAPIEN's loader
    reads it): what ``build_articulation`` would read, e.g. to read it on another thread beforehand."""
    files = {str(shape.geometry.mesh) for link in desc.links for shape in (*link.visuals, *link.collisions)
             if shape.geometry.kind == "mesh"}
    return {f: read_simple_obj(f) for f in sorted(files) if f.lower().endswith(".obj")}


def build_articulation(scene, desc: ObjectDescription, density: float, material, joint_friction: float = 0.05,
                       name: str | None = None, fix_root: bool = False, visuals: bool = True,
                       initial_pose: sapien.Pose | None = None, meshes: dict | None = None):
    """Build ``desc`` into ``scene`` (a ``sapien.Scene`` or a ManiSkill scene) and return the articulation.

    density: kg/m^3 of the convex collision volumes (the real files have no inertials).
    material: the physx material (friction) of every collision shape.
    meshes: ``read_meshes(desc)`` where the caller already has it (the files are read here otherwise).
    """
    builder = scene.create_articulation_builder()
    if initial_pose is not None:
        builder.initial_pose = initial_pose
    link_builders, meshes = {}, dict(meshes or {})
    for link in desc.links:  # topological order: parents first
        joint = desc.parent_joint(link.name)
        lb = builder.create_link_builder(link_builders[joint.parent] if joint else None)
        link_builders[link.name] = lb
        lb.set_name(link.name)
        lb.set_joint_name(joint.name if joint else "")
        if visuals:
            for v in link.visuals:
                _add_visual(lb, v.geometry, sapien.Pose(v.origin), v.name)
        for c in link.collisions:
            _add_collision(lb, c.geometry, sapien.Pose(c.origin), material, density)
        _use_array_visuals(lb, meshes)  # first: it reads the files the hulls then reuse
        _use_point_hulls(lb, meshes)
        if joint is None:
            lb.set_joint_properties("fixed" if fix_root else "undefined", [], sapien.Pose(), sapien.Pose())
        else:
            _set_joint(lb, joint, joint_friction)
    if "name" in inspect.signature(builder.build).parameters:  # ManiSkill's builder names at build time
        return builder.build(name=name or desc.name, fix_root_link=fix_root)
    art = builder.build(fix_root_link=fix_root)
    art.name = name or desc.name
    return art
