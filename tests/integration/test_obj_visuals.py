"""Visual meshes built from parsed OBJ arrays (perception.world.obj_visuals) equal SAPIEN's file-loaded ones:
the same arrays and materials, and the same rendered RGB, depth and link masks."""
from __future__ import annotations

import glob

import numpy as np
import pytest

sapien = pytest.importorskip("sapien")

import perception.world.articulation as articulation  # noqa: E402
from perception.assets.generator import generate_object  # noqa: E402
from perception.assets.layout import GeneratorConfig  # noqa: E402
from perception.assets.loader import load_partnet_mobility  # noqa: E402
from perception.assets.real import real_assets_dir  # noqa: E402
from perception.dataset.render_job import RenderJob, render_object  # noqa: E402
from perception.world.camera import CameraConfig, HeadCamera  # noqa: E402
from perception.world.obj_visuals import read_simple_obj, render_material  # noqa: E402
from perception.world.scene import CabinetWorld  # noqa: E402

_MATERIAL_FIELDS = ("base_color", "specular", "roughness", "metallic", "emission", "transmission", "ior",
                    "transmission_roughness")


@pytest.mark.render
@pytest.mark.parametrize("family", ["mixed", "drawers", "doors", "shelf"])
def test_parsed_meshes_equal_sapien_file_meshes_bit_for_bit(family, tmp_path):
    folder = generate_object(GeneratorConfig(family=family), 1, tmp_path)
    for path in sorted(glob.glob(f"{folder}/textured_objs/*.obj")):
        mesh = read_simple_obj(path)
        assert mesh is not None, path
        parts = sapien.render.RenderShapeTriangleMesh(path).get_parts()
        assert len(parts) == 1
        part = parts[0]
        np.testing.assert_array_equal(part.get_vertices(), mesh.vertices)
        np.testing.assert_array_equal(part.get_vertex_normal(), mesh.normals)
        np.testing.assert_array_equal(part.get_triangles(), np.arange(len(mesh.vertices)).reshape(-1, 3))
        assert not part.get_vertex_uv().any()
        ours = render_material(mesh.material)
        for field in _MATERIAL_FIELDS:
            assert getattr(ours, field) == getattr(part.material, field), (path, field)


def _frames(desc, job: RenderJob) -> dict:
    world = CabinetWorld(desc, job.scene)
    return render_object(world, HeadCamera(world.scene, job.camera), job, np.random.default_rng(7), 0)[0]


@pytest.mark.render
def test_array_visuals_render_the_same_frames_as_file_visuals(tmp_path, monkeypatch):
    desc = load_partnet_mobility(generate_object(GeneratorConfig(family="mixed"), 2, tmp_path))
    job = RenderJob(configs=2, views=3, camera=CameraConfig(width=96, height=96))
    fast = _frames(desc, job)
    world = CabinetWorld(desc, job.scene)
    shapes = [s for link in world.articulation.get_links()
              for c in link.entity.components if isinstance(c, sapien.render.RenderBodyComponent)
              for s in c.render_shapes]
    assert shapes and all(s.filename == "" for s in shapes)  # the fast path was taken
    assert {s.name for s in shapes} == {v.name for link in desc.links for v in link.visuals}
    monkeypatch.setattr(articulation, "_use_array_visuals", lambda link_builder, *meshes: None)
    slow = _frames(desc, job)
    for key in ("rgb", "depth", "mask"):
        np.testing.assert_array_equal(fast[key], slow[key], err_msg=key)


_MTL = "newmtl m\nKd 0.5 0.5 0.5\nKs 0.4 0.4 0.4\nNs 1\n"
_TRIANGLE = "mtllib a.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\n"


@pytest.mark.parametrize("obj, mtl", [
    (_TRIANGLE + "f 1//1 2//1 3//1\n", _MTL + "map_Kd tex.png\n"),  # textures
    (_TRIANGLE + "f 1//1 2//1 3//1\n", "newmtl m\nKd 0.5 0.5 0.5\n"),  # Assimp's defaults would apply
    (_TRIANGLE + "vt 0 0\nf 1/1/1 2/1/1 3/1/1\n", _MTL),  # UVs
    (_TRIANGLE + "f 1 2 3\n", _MTL),  # no normals: Assimp generates them
    (_TRIANGLE + "v 1 1 0\nf 1//1 2//1 4//1 3//1\n", _MTL),  # a quad
    (_TRIANGLE + "f 1//1 2//1 3//1\nusemtl m\nf 1//1 3//1 2//1\n", _MTL),  # two materials
    (_TRIANGLE + "g part\nf 1//1 2//1 3//1\n", _MTL),  # a group
    (_TRIANGLE + "f -3//1 -2//1 -1//1\n", _MTL),  # relative indices
])
def test_read_simple_obj_leaves_what_it_cannot_reproduce_to_sapien(obj, mtl, tmp_path):
    (tmp_path / "a.obj").write_text(obj)
    (tmp_path / "a.mtl").write_text(mtl)
    assert read_simple_obj(tmp_path / "a.obj") is None


def test_read_simple_obj_reads_a_simple_triangle(tmp_path):
    (tmp_path / "a.obj").write_text(_TRIANGLE + "f 3//1 2//1 1//1\n")
    (tmp_path / "a.mtl").write_text(_MTL)
    mesh = read_simple_obj(tmp_path / "a.obj")
    np.testing.assert_array_equal(mesh.vertices, [[0, 1, 0], [1, 0, 0], [0, 0, 0]])
    np.testing.assert_array_equal(mesh.normals, [[0, 0, 1]] * 3)
    assert mesh.material.diffuse == (0.5, 0.5, 0.5) and mesh.material.shininess == 1.0


@pytest.mark.render
def test_real_asset_files_parse_exactly_or_stay_on_the_file_loader():
    root = real_assets_dir()
    files = sorted(root.glob("*/textured_objs/*.obj"))
    if not files:
        pytest.skip(f"no real PartNet-Mobility assets under {root}")
    for path in files:  # today none parses: real parts have UVs and textures
        mesh = read_simple_obj(path)
        if mesh is not None:
            parts = sapien.render.RenderShapeTriangleMesh(str(path)).get_parts()
            assert len(parts) == 1
            np.testing.assert_array_equal(parts[0].get_vertices(), mesh.vertices)
            np.testing.assert_array_equal(parts[0].get_vertex_normal(), mesh.normals)
