"""Visual meshes of simple OBJ/MTL files built from in-memory arrays instead of SAPIEN's file loader.

Why: SAPIEN loads a file-based visual lazily at the first render, through Assimp (whose OBJ importer
zeroes a 16 MB buffer per file) and uploads each mesh with a wait, so a generated cabinet's first frame
costs many times a later one. A ``RenderShapeTriangleMesh`` built from arrays skips Assimp and renders its
first frame about as fast as a later one (measured: docs/results.md).

Exactness: ``read_simple_obj`` accepts only what it reproduces exactly as SAPIEN 3.0's loader
(svulkan2 ``SVModel::loadAsync``: Assimp with Triangulate | GenNormals | FlipUVs | PreTransformVertices)
would read it: one mesh of triangles, every corner with a normal, no texture coordinates, one ``usemtl``
whose MTL entry has no textures. Anything else returns None and stays on the file path (real
PartNet-Mobility parts usually have UVs and textures). ``tests/integration/test_obj_visuals.py`` checks
arrays, materials and rendered frames against the file path.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sapien

_OBJ_KEYS = {"v", "vn", "f", "usemtl", "mtllib"}
_MTL_KEYS = {"newmtl", "Ka", "Kd", "Ks", "Ns", "d", "illum"}


@dataclass(frozen=True)
class SimpleMaterial:
    """The MTL fields SAPIEN's loader reads from a texture-less OBJ material."""

    diffuse: tuple[float, float, float]
    """``Kd``, linear RGB in [0, 1]."""
    specular: tuple[float, float, float]
    """``Ks``."""
    shininess: float
    """``Ns`` (Phong exponent)."""
    opacity: float = 1.0
    """``d``."""


@dataclass(frozen=True)
class SimpleObjMesh:
    """One triangle mesh in face-corner order (as Assimp hands it over: corner k is vertex k)."""

    vertices: np.ndarray
    """(3T, 3) float32, mesh frame, file units."""
    normals: np.ndarray
    """(3T, 3) float32 per-corner normals, as written (not renormalized)."""
    material: SimpleMaterial


def _floats(tokens: list[str], n: int) -> list[float] | None:
    if len(tokens) != n:
        return None
    try:
        return [float(t) for t in tokens]
    except ValueError:
        return None


def read_simple_mtl(path: Path, name: str) -> SimpleMaterial | None:
    """Material ``name`` of the MTL file ``path``; None where it has textures or fields this module does
    not reproduce, where ``Kd``/``Ks``/``Ns`` are missing (Assimp's defaults would apply), or where
    ``name`` is absent or defined twice."""
    fields: dict[str, list[float]] | None = None
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError):
        return None
    for line in lines:
        tokens = line.split()
        if not tokens or tokens[0].startswith("#"):
            continue
        key, rest = tokens[0], tokens[1:]
        if key not in _MTL_KEYS:
            return None
        if key == "newmtl":
            if " ".join(rest) == name:
                if fields is not None:
                    return None
                fields = {}
                current = True
            else:
                current = False
            continue
        if fields is None or not current or key in ("Ka", "illum"):
            continue
        values = _floats(rest, 3 if key in ("Kd", "Ks") else 1)
        if values is None or key in fields:
            return None
        fields[key] = values
    if fields is None or not {"Kd", "Ks", "Ns"} <= fields.keys():
        return None
    return SimpleMaterial(tuple(fields["Kd"]), tuple(fields["Ks"]), fields["Ns"][0], fields.get("d", [1.0])[0])


def read_simple_obj(path: str | Path) -> SimpleObjMesh | None:
    """The mesh of OBJ file ``path``, or None where SAPIEN's file loader should read it instead (see the
    module docstring for what is accepted)."""
    path = Path(path)
    verts, norms, corners = [], [], []
    mtllib = usemtl = None
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError):
        return None
    for line in lines:
        tokens = line.split()
        if not tokens or tokens[0].startswith("#"):
            continue
        key, rest = tokens[0], tokens[1:]
        if key not in _OBJ_KEYS:
            return None  # groups, objects, UVs, smoothing, lines, points: Assimp's own business
        if key == "v" or key == "vn":
            if len(rest) != 3:  # 'v x y z r g b' carries vertex colours
                return None
            (verts if key == "v" else norms).append(rest)
        elif key == "f":
            if len(rest) != 3:  # polygons: left to Assimp's triangulation
                return None
            for token in rest:
                parts = token.split("/")
                if len(parts) != 3 or parts[1] or not parts[0].isdigit() or not parts[2].isdigit():
                    return None
                corners.append((int(parts[0]) - 1, int(parts[2]) - 1))
        elif key == "usemtl":
            if usemtl is not None or corners or len(rest) != 1:
                return None
            usemtl = rest[0]
        else:
            if mtllib is not None or len(rest) != 1:
                return None
            mtllib = rest[0]
    if not corners or mtllib is None or usemtl is None:
        return None
    index = np.array(corners)
    try:
        v = np.array(verts, dtype=np.float32)
        n = np.array(norms, dtype=np.float32)
    except ValueError:
        return None
    if index[:, 0].min() < 0 or index[:, 0].max() >= len(v) or index[:, 1].min() < 0 or index[:, 1].max() >= len(n):
        return None
    material = read_simple_mtl(path.parent / mtllib, usemtl)
    if material is None:
        return None
    return SimpleObjMesh(v[index[:, 0]], n[index[:, 1]], material)


def render_material(m: SimpleMaterial) -> sapien.render.RenderMaterial:
    """The ``RenderMaterial`` SAPIEN 3.0's loader makes of ``m``: roughness from the specular luminance and
    shininess, the default fresnel 0.5 (``specular``), ior 1 from Assimp's OBJ default, float32 maths."""
    f = np.float32
    ks = [f(c) for c in m.specular]
    intensity = ks[0] * f(0.2125) + ks[1] * f(0.7154) + ks[2] * f(0.0721)
    gloss = min(max(np.sqrt(f(m.shininess) / f(1000)), f(0)), f(1)) * intensity
    alpha = m.opacity if m.opacity >= 1e-5 else 1.0  # SAPIEN: a fully transparent material is a modeling error
    return sapien.render.RenderMaterial(emission=[0.0, 0.0, 0.0, 1.0], base_color=[*m.diffuse, alpha], specular=0.5,
                                        roughness=float(f(1) - gloss), metallic=0.0, transmission=0.0, ior=1.0)


def visual_shape(mesh: SimpleObjMesh, scale) -> sapien.render.RenderShapeTriangleMesh:
    """A render shape of ``mesh`` scaled by ``scale`` (3,), as ``RenderShapeTriangleMesh(filename, scale)``
    would give it."""
    count = len(mesh.vertices)
    shape = sapien.render.RenderShapeTriangleMesh(
        mesh.vertices, np.arange(count, dtype=np.uint32).reshape(-1, 3), mesh.normals,
        np.zeros((count, 2), dtype=np.float32), render_material(mesh.material))
    shape.set_scale(np.asarray(scale, dtype=np.float32))
    if np.prod(scale) < 0:
        shape.set_front_face("clockwise")
    return shape
