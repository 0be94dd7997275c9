"""Seeded procedural textures (wood grain, mottled noise) written as PNG images for textured OBJ parts.

Pixels are sRGB uint8; a texture tiles one repeat per ``obj_writer.textured_obj_text`` tile (0.6 m). Every
draw comes from a ``numpy.random.Generator`` built from the given seed, so the same seed writes the same
bytes (PIL's PNG encoder is deterministic).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

SIZE = 256  # pixels per side


def _smooth_noise(rng: np.random.Generator, size: int, cells: int) -> np.ndarray:
    """(size, size) noise in [0, 1]: a random ``cells`` x ``cells`` grid, bilinearly upsampled, tiling."""
    grid = rng.random((cells, cells))
    t = np.arange(size) * cells / size
    i0 = np.floor(t).astype(int)
    f = t - i0
    i1 = (i0 + 1) % cells
    rows = grid[i0] * (1 - f)[:, None] + grid[i1] * f[:, None]
    return rows[:, i0] * (1 - f)[None, :] + rows[:, i1] * f[None, :]


def texture_image(pattern: str, rgb: tuple[float, float, float], seed: int, size: int = SIZE) -> np.ndarray:
    """(size, size, 3) uint8 image: ``wood`` (grain lines along u, i.e. along the image's x axis) or ``noise``
    around the colour ``rgb`` (values in [0, 1])."""
    rng = np.random.default_rng(seed)
    base = np.asarray(rgb, float)
    if pattern == "wood":
        warp = 0.6 * _smooth_noise(rng, size, 4) + 0.1 * _smooth_noise(rng, size, 16)
        v = np.arange(size)[:, None] / size
        rings = float(rng.choice([24, 32, 40, 48]))  # whole numbers of lines per repeat, so it tiles
        grain = 0.5 + 0.5 * np.sin(2 * np.pi * (v * rings + 0.9 * warp))
        fine = _smooth_noise(rng, size, 64)
        shade = 0.86 + 0.12 * grain ** 4 + 0.05 * (fine - 0.5)
    elif pattern == "noise":
        shade = 0.85 + 0.15 * _smooth_noise(rng, size, 8) + 0.08 * (_smooth_noise(rng, size, 48) - 0.5)
    else:
        raise ValueError(f"texture pattern {pattern!r} is not wood or noise")
    image = np.clip(base[None, None, :] * shade[..., None], 0.0, 1.0)
    return np.round(image * 255).astype(np.uint8)


def write_texture(path: Path, pattern: str, rgb: tuple[float, float, float], seed: int) -> None:
    """Write ``texture_image`` as a PNG at ``path``."""
    Image.fromarray(texture_image(pattern, rgb, seed)).save(path, format="PNG", optimize=False)
