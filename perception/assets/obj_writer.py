"""A direct Wavefront OBJ/MTL writer for the generator's small triangle meshes.

It writes byte for byte what ``trimesh.exchange.obj.export_obj(mesh, include_normals=True,
include_texture=True, return_texture=True, mtl_name=..., header=None)`` writes for a ``trimesh.Trimesh``
carrying one ``SimpleMaterial`` and no UVs, without building a ``Trimesh`` (its cache, hashing and scipy
sparse matrix cost more than the meshes themselves). The vertex normals follow
``trimesh.geometry.weighted_vertex_normals`` step for step, summing each vertex's corner-angle-weighted face
normals in face order as its sparse product does, so the floats are the same, not merely close.
``tests/unit/test_obj_writer.py`` pins the equality against trimesh's own export.
"""
from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np
from trimesh import triangles as tri_ops
from trimesh import util as tm_util
from trimesh.visual.material import SimpleMaterial


class TriMesh(NamedTuple):
    """A triangle mesh as plain arrays (object frame, metres)."""

    vertices: np.ndarray
    """(V, 3) float64 positions."""
    faces: np.ndarray
    """(F, 3) int64 vertex indices, counter-clockwise seen from outside."""
    face_normals: np.ndarray
    """(F, 3) float64 unit normals, as trimesh would hold for this mesh."""


def vertex_normals(mesh: TriMesh) -> np.ndarray:
    """(V, 3) unit vertex normals, exactly ``trimesh.Trimesh(...).vertex_normals`` for the same arrays."""
    faces, face_normals = mesh.faces, mesh.face_normals
    count = len(mesh.vertices)
    face_angles = tri_ops.angles(mesh.vertices[faces])
    face_ok = tm_util.diagonal_dot(face_normals, face_normals) > 0.5
    if not face_ok.all():
        faces, face_normals, face_angles = faces[face_ok], face_normals[face_ok], face_angles[face_ok]
    if not face_angles.all():
        weight = np.bincount(faces.ravel(), weights=face_angles.ravel(), minlength=count)
        face_angles = np.where(weight[faces] > 0.0, face_angles, 1.0)
    # trimesh's (vertex x face) sparse product adds each vertex's terms in face order; bincount adds its
    # weights in input order, and faces.ravel() is face-major, so every sum is formed in the same order.
    rows = faces.ravel()
    weighted = face_angles.ravel()[:, None] * np.repeat(face_normals, faces.shape[1], axis=0)
    summed = np.column_stack([np.bincount(rows, weights=weighted[:, k], minlength=count) for k in range(3)])
    return tm_util.unitize(summed)


@lru_cache(maxsize=None)
def _row_format(kind: str, rows: int) -> str:
    fmt = {"v": "v {:.8f} {:.8f} {:.8f}", "vn": "vn {:.8f} {:.8f} {:.8f}", "f": "f {}//{} {}//{} {}//{}"}[kind]
    return "\n".join([fmt] * rows)


def obj_text(mesh: TriMesh, mtl_name: str, material_name: str) -> str:
    """The OBJ text of ``mesh`` with vertex normals, using material ``material_name`` from ``mtl_name``."""
    nv, nf = len(mesh.vertices), len(mesh.faces)
    v = _row_format("v", nv).format(*mesh.vertices.ravel().tolist())
    vn = _row_format("vn", nv).format(*vertex_normals(mesh).ravel().tolist())
    f = _row_format("f", nf).format(*np.repeat(mesh.faces.ravel() + 1, 2).tolist())
    return f"mtllib {mtl_name}\nusemtl {material_name}\n{v}\n{vn}\n{f}\n\n"


@lru_cache(maxsize=256)
def mtl_bytes(material_name: str, rgba: tuple[int, int, int, int]) -> bytes:
    """The MTL file of one diffuse colour, as trimesh's ``SimpleMaterial.to_obj`` writes it."""
    data, _ = SimpleMaterial(diffuse=list(rgba), name=material_name).to_obj(name=material_name)
    return data[f"{material_name}.mtl"]
