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


def planar_uvs(mesh: TriMesh, tile: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unwelded corners of ``mesh`` with planar texture coordinates, for a textured OBJ.

    Returns (3F, 3) positions, (3F, 2) UVs and (3F, 3) normals (each corner its face's normal). Each face
    is projected along its dominant normal axis; u runs along the mesh's longer remaining extent (the grain
    of a board follows its length), one texture repeat per ``tile`` metres."""
    corners = mesh.vertices[mesh.faces].reshape(-1, 3)
    normals = np.repeat(mesh.face_normals, 3, axis=0)
    extent = np.ptp(mesh.vertices, axis=0)
    uv = np.empty((len(corners), 2))
    dominant = np.repeat(np.abs(mesh.face_normals).argmax(axis=1), 3)
    for k in range(3):
        a, b = [i for i in range(3) if i != k]
        if extent[b] > extent[a]:
            a, b = b, a
        rows = dominant == k
        uv[rows] = corners[rows][:, [a, b]] / tile
    return corners, uv, normals


def textured_obj_text(mesh: TriMesh, mtl_name: str, material_name: str, tile: float = 0.6) -> str:
    """The OBJ text of ``mesh`` with planar UVs (``planar_uvs``) and flat normals, using ``material_name``."""
    corners, uv, normals = planar_uvs(mesh, tile)
    n = len(corners)
    v = "\n".join(f"v {x:.8f} {y:.8f} {z:.8f}" for x, y, z in corners.tolist())
    vt = "\n".join(f"vt {a:.6f} {b:.6f}" for a, b in uv.tolist())
    vn = "\n".join(f"vn {x:.8f} {y:.8f} {z:.8f}" for x, y, z in normals.tolist())
    f = "\n".join(f"f {i}/{i}/{i} {i + 1}/{i + 1}/{i + 1} {i + 2}/{i + 2}/{i + 2}" for i in range(1, n + 1, 3))
    return f"mtllib {mtl_name}\nusemtl {material_name}\n{v}\n{vt}\n{vn}\n{f}\n\n"


def textured_mtl_bytes(material_name: str, texture: str) -> bytes:
    """An MTL entry whose diffuse colour is the image file ``texture`` (beside the MTL; white ``Kd``)."""
    return (f"newmtl {material_name}\nKa 1.00000000 1.00000000 1.00000000\nKd 1.00000000 1.00000000 1.00000000\n"
            f"Ks 0.10000000 0.10000000 0.10000000\nNs 10.00000000\nmap_Kd {texture}\n").encode()
