"""Procedural generator: determinism, families, PartNet-Mobility format."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from perception.assets import load_partnet_mobility
from perception.assets.generator import generate_object
from perception.assets.layout import FAMILY_KIND_WEIGHTS, GeneratorConfig

FAMILIES = tuple(FAMILY_KIND_WEIGHTS)


def _files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("family", FAMILIES)
def test_same_seed_gives_identical_files(tmp_path, family):
    a = generate_object(GeneratorConfig(family=family), 7, tmp_path / "a")
    b = generate_object(GeneratorConfig(family=family), 7, tmp_path / "b")
    assert _files(a) == _files(b)
    c = generate_object(GeneratorConfig(family=family), 8, tmp_path / "c")
    assert _files(a) != _files(c)


@pytest.mark.parametrize("family", FAMILIES)
def test_family_has_the_right_joints_and_format(tmp_path, family):
    kinds = set()
    for seed in range(4):
        folder = generate_object(GeneratorConfig(family=family), seed, tmp_path)
        for name in ("mobility.urdf", "semantics.txt", "meta.json", "mobility_v2.json"):
            assert (folder / name).is_file(), name
        assert list((folder / "textured_objs").glob("*.mtl"))
        assert json.loads((folder / "meta.json").read_text())["model_cat"] == "StorageFurniture"
        desc = load_partnet_mobility(folder)
        assert desc.root == "base" and not desc.link("base").visuals
        types = {j.type for j in desc.movable_joints}
        kinds |= types
        assert {link.semantic for link in desc.links if link.name != "base"} >= {"furniture_body"}
        if family != "shelf":
            assert desc.movable_joints, "drawers/doors/mixed objects always have a joint"
    expected = {"shelf": set(), "drawers": {"prismatic"}, "doors": {"revolute"}, "mixed": None}[family]
    if expected is not None:
        assert kinds == expected


def test_unknown_family_is_named(tmp_path):
    with pytest.raises(ValueError, match="'cupboard'"):
        generate_object(GeneratorConfig(family="cupboard"), 0, tmp_path)


def test_existing_object_is_reused_and_no_temp_left(tmp_path):
    first = generate_object(GeneratorConfig(family="drawers"), 1, tmp_path)
    mtime = (first / "mobility.urdf").stat().st_mtime_ns
    assert generate_object(GeneratorConfig(family="drawers"), 1, tmp_path) == first
    assert (first / "mobility.urdf").stat().st_mtime_ns == mtime
    assert [p.name for p in tmp_path.iterdir()] == [first.name]


def test_a_parallel_job_that_renames_its_copy_first_wins_without_an_error(tmp_path, monkeypatch):
    """Regression: two sweep jobs generating one object both found no folder, and the second's rename onto
    the first's finished folder raised "Directory not empty", killing that job."""
    import perception.assets.generator as generator

    other = tmp_path / "other"
    expected = _files(generate_object(GeneratorConfig(family="drawers"), 3, other))
    real_write = generator.write_layout

    def write_while_another_job_finishes(lay, folder, name, meta=None):
        real_write(lay, folder, name, meta)
        if not (tmp_path / name).exists():  # the other job finishes in between (its write is the plain one)
            monkeypatch.setattr(generator, "write_layout", real_write)
            generate_object(GeneratorConfig(family="drawers"), 3, tmp_path)

    monkeypatch.setattr(generator, "write_layout", write_while_another_job_finishes)
    monkeypatch.setattr(generator.os, "getpid", lambda pid=iter(range(10**6)): next(pid))  # distinct temp names
    final = generate_object(GeneratorConfig(family="drawers"), 3, tmp_path)
    assert _files(final) == expected
    assert [p.name for p in tmp_path.iterdir() if p.name != "other"] == [final.name]  # no temp folder left
