"""Fixtures shared by the whole suite: the render device, real and generated objects, a hand-made belief.

``cabinet_belief``'s cabinet faces -x (the camera stands at x = -1.5). Link 0 is a drawer front (0.4 x 0.2 m,
x = 0, y in [0.1, 0.5], z in [0.5, 0.7]); link 1 a door front (x = 0, y in [0.1, 0.5], z in [0.1, 0.45]).
Particles: 0 = truth (drawer prismatic along -x, door revolute about its left edge), 1 = drawer axis 30
degrees off, 2 = drawer as a door hinged at its left edge, 3 = drawer axis 8 degrees off.

Each fixture that needs something the machine may lack skips with the reason: no SAPIEN render device
(``source scripts/env.sh`` points SAPIEN at the lavapipe ICD), or no real PartNet-Mobility assets under
``STRUG_ASSETS`` (``perception.assets.real``; they are never copied into the repository).
"""
from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from perception.assets.generator import generate_object
from perception.assets.layout import GeneratorConfig
from perception.assets.real import real_asset_dir
from perception.belief.particles import KinematicBelief


@functools.cache
def _render_error() -> str | None:
    try:
        import sapien

        sapien.render.RenderSystem()
    except Exception as e:  # noqa: BLE001 - any failure means "no renderer here"
        return f"{type(e).__name__}: {e}"
    return None


@pytest.fixture(scope="session")
def renderer() -> None:
    """Skip unless SAPIEN can create a render device (lavapipe via scripts/env.sh, or a GPU)."""
    error = _render_error()
    if error:
        pytest.skip(f"no SAPIEN render device (source scripts/env.sh for the lavapipe ICD): {error}")


def _real_asset_or_skip(asset_id: str) -> Path:
    try:
        return real_asset_dir(asset_id)
    except FileNotFoundError as e:
        pytest.skip(str(e))


@pytest.fixture(scope="session")
def real_asset() -> Callable[[str], Path]:
    """``real_asset(asset_id)``: the real object's folder, or skip the test saying where it was looked for."""
    return _real_asset_or_skip


def _generated(root: Path, family: str, seed: int = 0) -> Path:
    return generate_object(GeneratorConfig(family=family), seed, root)


@pytest.fixture(scope="session")
def generated() -> Callable[..., Path]:
    """``generated(root, family, seed=0)``: a generated object of ``family`` under ``root`` (the generator's
    resume rule reuses one already there)."""
    return _generated


def _face(y0, y1, z0, z1, step=0.02):
    ys, zs = np.meshgrid(np.arange(y0, y1 + 1e-9, step), np.arange(z0, z1 + 1e-9, step), indexing="ij")
    return np.stack([np.zeros(ys.size), ys.ravel(), zs.ravel()], axis=1)


def _camera() -> tuple[np.ndarray, np.ndarray]:
    k = np.array([[80.0, 0, 64], [0, 80.0, 64], [0, 0, 1]])
    # OpenCV camera at x = -1.5 looking along +x: camera z = world x, camera x = -world y, camera y = -world z
    rot = np.array([[0.0, -1, 0], [0, 0, -1], [1, 0, 0]])
    ext = np.eye(4)
    ext[:3, :3] = rot
    ext[:3, 3] = -rot @ np.array([-1.5, 0.3, 0.4])
    return k, ext


def _tilted(angle_deg: float) -> np.ndarray:
    """The drawer's opening direction (-x) turned by ``angle_deg`` about the vertical."""
    a = np.deg2rad(angle_deg)
    return np.array([-np.cos(a), np.sin(a), 0.0])


def _cabinet_belief(meta: dict | None = None) -> KinematicBelief:
    drawer, door = _face(0.1, 0.5, 0.5, 0.7), _face(0.1, 0.5, 0.1, 0.45)
    body = np.concatenate([_face(0.0, 0.6, 0.0, 0.08), _face(0.0, 0.6, 0.72, 0.8)])
    points = np.concatenate([drawer, door, body])
    segments = np.zeros((2, len(points)), bool)
    segments[0, :len(drawer)] = True
    segments[1, len(drawer):len(drawer) + len(door)] = True
    m = 4
    joint_type = np.array([[0, 1], [0, 1], [1, 1], [0, 1]])
    axis = np.zeros((m, 2, 3))
    origin = np.zeros((m, 2, 3))
    axis[:, 1] = [0, 0, 1.0]  # door: hinge at y = 0.1, opening towards the camera (-x) for positive angles
    origin[:, 1] = [0, 0.1, 0.3]
    axis[0, 0], axis[1, 0], axis[3, 0] = _tilted(0), _tilted(30), _tilted(8)
    origin[[0, 1, 3], 0] = [0, 0.3, 0.6]
    axis[2, 0], origin[2, 0] = [0, 0, 1.0], [0, 0.1, 0.6]
    lower = np.zeros((m, 2))
    upper = np.where(joint_type == 0, 0.3, np.pi / 2)
    k, ext = _camera()
    return KinematicBelief(points, segments, np.array([0, 1]), joint_type, axis, origin, lower, upper,
                           np.zeros((m, 2)), np.zeros(m), k[None], ext[None], (128, 128), meta or {})


@pytest.fixture(scope="session")
def cabinet_belief() -> Callable[..., KinematicBelief]:
    """``cabinet_belief(meta=None)``: a fresh hand-made 4-particle belief over the small cabinet above."""
    return _cabinet_belief
