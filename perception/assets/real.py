"""Where the real PartNet-Mobility objects are: the ``STRUG_ASSETS`` folder, never copied into the repository.

The default, ``../shared/assets/partnet_mobility`` next to the repository, is the one ``conf/paths`` uses.
"""
from __future__ import annotations

import os
from pathlib import Path

ASSETS_ENV = "STRUG_ASSETS"
DEFAULT_ASSETS_DIR = Path(__file__).resolve().parents[3] / "shared" / "assets" / "partnet_mobility"


def real_assets_dir() -> Path:
    """The PartNet-Mobility folder named by ``STRUG_ASSETS`` (else the default); it may not exist."""
    return Path(os.environ.get(ASSETS_ENV, DEFAULT_ASSETS_DIR))


def real_asset_dir(asset_id: str) -> Path:
    """The folder of real object ``asset_id`` (holding ``mobility.urdf``), or a FileNotFoundError saying where
    it was looked for."""
    root = real_assets_dir()
    if not root.is_dir():
        raise FileNotFoundError(f"real PartNet-Mobility assets not found at {root} (set {ASSETS_ENV})")
    path = root / asset_id
    if not (path / "mobility.urdf").is_file():
        raise FileNotFoundError(f"real asset {asset_id}: no mobility.urdf under {path} (set {ASSETS_ENV})")
    return path
