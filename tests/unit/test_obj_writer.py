"""The generator's direct OBJ/MTL writer against trimesh's export, and its files against digests that
trimesh's export produced before the writer replaced it (regression: same bytes, 4 families x 8 seeds)."""
from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
import trimesh
from trimesh.visual.material import SimpleMaterial

from perception.assets import generator as gen
from perception.assets import primitives
from perception.assets.layout import GeneratorConfig, sample_layout
from perception.assets.obj_writer import TriMesh, mtl_bytes, obj_text

FAMILIES = ("shelf", "drawers", "doors", "mixed")
SEEDS = range(8)

# sha256 (first 16 hex digits) over each folder's (relative path, NUL, bytes), sorted by path, written
# with trimesh.exchange.obj.export_obj (trimesh 5.2.4) before the direct writer; negative zeros in OBJ text
# canonicalised (see _folder_digest; re-pinned on an AVX2-only CPU, where the earlier pins failed in 7 folders,
# every one of them with negative zeros).
EXPECTED_FOLDER_DIGESTS = {
    "doors_0": "b2f84b08204caed0", "doors_1": "abff004882e295a0", "doors_2": "3c380bb15d3d7c1e",
    "doors_3": "2f2ba5fe448752e6", "doors_4": "2ca1ba1d91cb1337", "doors_5": "5f09aac64564e960",
    "doors_6": "c1f1da65a48b2fcf", "doors_7": "9e57319df1cb130c",
    "drawers_0": "0fcac539f22a10e6", "drawers_1": "37e84db51d0d8d8d", "drawers_2": "ad0684cb2434d5c3",
    "drawers_3": "6fe2985c35c65a9c", "drawers_4": "56bfec6d4f3c877e", "drawers_5": "ce1777e865e3c59c",
    "drawers_6": "25717a5e0c1935cd", "drawers_7": "1af35a3d9f9c150d",
    "mixed_0": "f156d73d656c1c0b", "mixed_1": "68f120c67b3a95ef", "mixed_2": "5935f3a950404569",
    "mixed_3": "dc03e2f79818b6d0", "mixed_4": "6f930485a8a978f8", "mixed_5": "c0a345281bce80b8",
    "mixed_6": "318a11006788dc3e", "mixed_7": "0a6dfd051810dfff",
    "shelf_0": "83c233748063a0ea", "shelf_1": "6bc462307dc5d172", "shelf_2": "050e418d52135a20",
    "shelf_3": "bb43efedc879598d", "shelf_4": "a53258e24511480f", "shelf_5": "89470dbf5547d616",
    "shelf_6": "aab67c792e47e053", "shelf_7": "6dcb157522100df3",
}


def _folder_digest(folder: Path) -> str:
    """Digest of a folder's files; in OBJ files "-0.00000000" counts as "0.00000000": the sign of a value
    within 1e-16 of zero (cylinder and sphere vertices) follows the CPU's SIMD trigonometry (AVX2 vs AVX-512
    numpy kernels), not the generator."""
    h = hashlib.sha256()
    for path in sorted(p for p in folder.rglob("*") if p.is_file()):
        data = path.read_bytes()
        if path.suffix == ".obj":
            data = data.replace(b"-0.00000000", b"0.00000000")
        h.update(str(path.relative_to(folder)).encode() + b"\0" + data)
    return h.hexdigest()[:16]


def _trimesh_export(mesh: TriMesh, name: str, material: str, rgba) -> tuple[str, bytes]:
    tm = trimesh.Trimesh(vertices=mesh.vertices, faces=mesh.faces, face_normals=mesh.face_normals, process=False)
    tm.visual = trimesh.visual.TextureVisuals(material=SimpleMaterial(diffuse=list(rgba), name=material))
    text, extra = trimesh.exchange.obj.export_obj(tm, include_normals=True, include_texture=True,
                                                  return_texture=True, mtl_name=f"{name}.mtl", header=None)
    return text, extra[f"{name}.mtl"]


def _layout_meshes(family: str, seed: int):
    lay = sample_layout(GeneratorConfig(family=family), np.random.default_rng(np.random.SeedSequence(seed)))
    meshes = [(m, "body") for _, m in gen._body_parts(lay)]
    for comp in lay.compartments:
        if comp.kind != "open":
            meshes += [(m, color) for _, m, color in gen._moving_parts(lay, comp)[0]]
    return lay, meshes


@pytest.mark.parametrize("family", FAMILIES)
def test_direct_writer_matches_trimesh_export(family):
    for seed in SEEDS:
        lay, meshes = _layout_meshes(family, seed)
        for k, (mesh, color) in enumerate(meshes):
            rgba = tuple(int(255 * v) for v in lay.colors[color]) + (255,)
            text, mtl = _trimesh_export(mesh, f"original-{k}", f"material_{color}", rgba)
            assert obj_text(mesh, f"original-{k}.mtl", f"material_{color}") == text, (family, seed, k)
            assert mtl_bytes(f"material_{color}", rgba) == mtl


def test_box_arrays_match_trimesh_box():
    lo, hi = (-0.31, -0.2, 0.14), (0.02, 0.25, 0.1541)
    ref = trimesh.creation.box(extents=np.subtract(hi, lo),
                               transform=trimesh.transformations.translation_matrix(np.add(lo, hi) / 2))
    box = primitives.box(lo, hi)
    assert np.array_equal(box.vertices, ref.vertices) and np.array_equal(box.faces, ref.faces)
    assert np.array_equal(box.face_normals, ref.face_normals)


def test_generated_folders_keep_their_bytes(tmp_path):
    got = {}
    for family in FAMILIES:
        for seed in SEEDS:
            got[f"{family}_{seed}"] = _folder_digest(gen.generate_object(GeneratorConfig(family=family), seed, tmp_path))
    assert got == EXPECTED_FOLDER_DIGESTS
