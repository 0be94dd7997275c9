"""Shared helpers for the asset/world/render tests (imported by path; not a pytest conftest).

Real assets are found through ``STRUG_ASSETS`` (default ``../shared/assets/partnet_mobility`` next to the
repository) and never copied into the repository.
"""
from __future__ import annotations

import functools
import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
REAL_IDS = ("40147", "41083", "24644")
FAMILIES = ("shelf", "drawers", "doors", "mixed")


def assets_dir() -> Path:
    """The real PartNet-Mobility folder, or skip the test with the reason."""
    path = Path(os.environ.get("STRUG_ASSETS", REPO.parent / "shared" / "assets" / "partnet_mobility"))
    if not path.is_dir():
        pytest.skip(f"real PartNet-Mobility assets not found at {path} (set STRUG_ASSETS)")
    return path


def real_asset(asset_id: str) -> Path:
    path = assets_dir() / asset_id
    if not (path / "mobility.urdf").is_file():
        pytest.skip(f"real asset {asset_id} missing under {path.parent}")
    return path


@functools.cache
def _render_error() -> str | None:
    try:
        import sapien

        sapien.render.RenderSystem()
    except Exception as e:  # noqa: BLE001 - any failure means "no renderer here"
        return f"{type(e).__name__}: {e}"
    return None


def require_renderer() -> None:
    """Skip unless SAPIEN can create a render device (lavapipe via scripts/env.sh, or a GPU)."""
    error = _render_error()
    if error:
        pytest.skip(f"no SAPIEN render device (source scripts/env.sh for the lavapipe ICD): {error}")


def generated(tmp_root: Path, family: str, seed: int = 0) -> Path:
    """A generated object of ``family`` under ``tmp_root`` (cached by the generator's resume rule)."""
    from perception.assets.generator import generate_object
    from perception.assets.layout import GeneratorConfig

    return generate_object(GeneratorConfig(family=family), seed, tmp_root)
