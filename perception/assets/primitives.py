"""Convex mesh primitives of the generator (boxes, cylinders, hulls) as plain ``TriMesh`` arrays.

Object frame, metres. Each primitive is convex, so a part written as its own OBJ file gets an exact
collision hull in SAPIEN (which builds one convex hull per file).
"""
from __future__ import annotations

import numpy as np
import trimesh

from perception.assets.obj_writer import TriMesh

# trimesh.creation.box's unit cube; box() repeats its arithmetic so the vertices are the same floats.
_CUBE = trimesh.creation._data["box"]
_CUBE_VERTICES = np.array(_CUBE["vertices"], dtype=np.float64)
_CUBE_FACES = np.array(_CUBE["faces"], dtype=np.int64)
_CUBE_NORMALS = np.array(_CUBE["face_normals"], dtype=np.float64)


def box(lo, hi) -> TriMesh:
    """The axis-aligned box from ``lo`` to ``hi``: ``trimesh.creation.box(extents, translation)`` as arrays."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    vertices = (_CUBE_VERTICES - 0.5) * (hi - lo)
    vertices = trimesh.transformations.transform_points(
        vertices, trimesh.transformations.translation_matrix((lo + hi) / 2))
    return TriMesh(vertices, _CUBE_FACES, _CUBE_NORMALS)


def arrays(mesh: trimesh.Trimesh) -> TriMesh:
    """A trimesh mesh as plain arrays."""
    return TriMesh(np.asarray(mesh.vertices), np.asarray(mesh.faces), np.asarray(mesh.face_normals))


def cylinder(radius: float, p0: np.ndarray, p1: np.ndarray, sections: int = 12) -> trimesh.Trimesh:
    """A cylinder of ``radius`` (m) from point ``p0`` to ``p1``."""
    return trimesh.creation.cylinder(radius=radius, segment=np.stack([p0, p1]), sections=sections)


def hull(points: np.ndarray) -> TriMesh:
    """The convex hull of (N, 3) points."""
    return arrays(trimesh.convex.convex_hull(np.asarray(points, float)))
