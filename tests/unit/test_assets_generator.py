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
    expected = {"shelf": set(), "drawers": {"prismatic"}, "doors": {"revolute"}, "table": {"prismatic"}}.get(family)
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


# sha256 over (relative path, bytes) of every file, computed from the generator before the furniture
# randomisation existed: default configs and the existing object groups must keep writing these files.
PINNED = {
    ("mixed", 0): "47859976fc99a50c708de3169236afb1750c6eeac374239fb3828a56dd19b3b6",
    ("mixed", 5): "433c4f7d7f330533ca635ff39d474f5af8c6f786b078e7586b24bb1af490574d",
    ("drawers", 0): "6d3512b64970366dcc87b1e45844e3da34409e834f0ff8d74f4c22a9e63318b4",
    ("drawers", 5): "ed593c851b39c155126f62521366c4676e7e0298b8f07d1c0a861f90a042b1b0",
    ("doors", 0): "859cbb13015bafa4b4bdf6ef10c81e7f4af0ca6a2ae0ce8c9ad9aa5efb4ead59",
    ("doors", 5): "7dfc27028c2ffc6f73fa587264bb86f7844985271e78b22080f46c636e4244f3",
    ("shelf", 0): "c7578109f0467a4942c52a1789634c209c9c17658318a749c631ae3858c6aedf",
    ("shelf", 5): "0179d87766e77792acd0142636be2223f8eb1c83b4a019a232dfa51e9e29e25b",
    ("default", 3): "2f15b0c9883fbf53e31f82f0d428f9696dbfa6afe53e2d3523b130d5b6365cfa",
}
REPO = Path(__file__).resolve().parents[2]


def _digest(folder: Path) -> str:
    import hashlib

    h = hashlib.sha256()
    for name, data in _files(folder).items():
        h.update(name.encode())
        h.update(data)
    return h.hexdigest()


def _group_config(group: str) -> GeneratorConfig:
    import yaml

    if group == "default":
        return GeneratorConfig()
    raw = yaml.safe_load((REPO / "conf" / "object" / f"{group}.yaml").read_text())["generator"]
    return GeneratorConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in raw.items()})


@pytest.mark.parametrize("group, seed", sorted(PINNED))
def test_existing_groups_write_the_pinned_files(tmp_path, group, seed):
    folder = generate_object(_group_config(group), seed, tmp_path)
    assert _digest(folder) == PINNED[group, seed]


def test_default_render_job_keeps_its_config_hash():
    """The manifest config of a default job (no furniture options, fixed lighting) is the one it had."""
    import hashlib

    from perception.dataset.render_job import RenderJob

    text = json.dumps(RenderJob().as_dict(), sort_keys=True).encode()
    assert hashlib.sha256(text).hexdigest() == "bcb9202931eaf219ee51d120335262021f7494126655bcb9b7438a53524227d0"
