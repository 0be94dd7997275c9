"""The furniture handle shapes (issue 21): long bars, edge pulls, cup pulls, T-bars; each a list of convex
pieces (one OBJ file each, so their collision hulls keep the gap a finger goes into).

Object frame (x right, y up, z out of the front), metres; a front is ``(x0, x1, y0, y1)`` with its outer
face at ``z``.
"""
from __future__ import annotations

import numpy as np

from perception.assets.layout import FURNITURE_HANDLES, Compartment
from perception.assets.obj_writer import TriMesh
from perception.assets.primitives import arrays, box, cylinder, hull
from perception.assets.style import FrontStyle

SHAPES = FURNITURE_HANDLES


def _centre(comp: Compartment, front, half: float, vertical: bool, margin: float = 0.02) -> np.ndarray:
    """Handle centre from ``comp.handle_uv``, kept so that a handle of half-length ``half`` fits the front."""
    x0, x1, y0, y1 = front
    hx = margin if vertical else half + 0.01
    hy = half + 0.01 if vertical else margin
    cx = x0 + comp.handle_uv[0] * (x1 - x0)
    cy = y0 + comp.handle_uv[1] * (y1 - y0)
    cx = float(np.clip(cx, x0 + hx, x1 - hx)) if x1 - x0 > 2 * hx else (x0 + x1) / 2
    cy = float(np.clip(cy, y0 + hy, y1 - hy)) if y1 - y0 > 2 * hy else (y0 + y1) / 2
    return np.array([cx, cy, 0.0])


def handle_pieces(comp: Compartment, style: FrontStyle, front, z: float) -> list[TriMesh]:
    """The convex pieces of handle ``comp.handle`` (one of ``SHAPES``) on ``front``."""
    x0, x1, y0, y1 = front
    fw, fh = x1 - x0, y1 - y0
    vertical = comp.kind == "door" and comp.hinge in ("left", "right")
    span = fh if vertical else fw
    unit = np.array([0.0, 1.0, 0.0]) if vertical else np.array([1.0, 0.0, 0.0])
    out_dir = np.array([0.0, 0.0, 1.0])
    if comp.handle == "edge_pull":  # a lip along the top edge of the front (bottom edge of a flap hinged on top)
        half = 0.5 * min(style.handle_length * 2, fw - 0.02)
        cx = float(np.clip(x0 + comp.handle_uv[0] * fw, x0 + half + 0.005, x1 - half - 0.005))
        top = y1 if comp.hinge != "top" else y0 + 0.025
        return [box((cx - half, top - 0.025, z), (cx + half, top - 0.004, z + 0.006)),
                box((cx - half, top - 0.01, z + 0.006), (cx + half, top - 0.004, z + 0.024)),
                box((cx - half, top - 0.03, z + 0.018), (cx + half, top - 0.01, z + 0.024))]
    if comp.handle == "long_bar":
        half = 0.5 * min(style.handle_length, span - 0.04)
        c = _centre(comp, front, half, vertical) + [0, 0, z]
        out = out_dir * style.handle_standoff
        posts = [arrays(cylinder(0.005, c + s * 0.85 * half * unit, c + s * 0.85 * half * unit + out)) for s in (-1, 1)]
        return [arrays(cylinder(0.007, c - half * unit + out, c + half * unit + out, 16)), *posts]
    if comp.handle == "cup":  # a half-round shell below its mounting edge, as one convex D-shaped piece
        half = 0.5 * min(0.09, fw - 0.03)
        c = _centre(comp, front, half, False) + [0, 0, z]
        angles = np.linspace(0.0, np.pi / 2, 7)
        r = 0.022
        arc = [(0.0, -r * np.cos(a), r * np.sin(a) * 0.9) for a in angles]
        pts = [c + [sx * half, y, zz] for sx in (-1, 1) for (_, y, zz) in arc]
        pts += [c + [sx * half, 0.004, 0.0] for sx in (-1, 1)] + [c + [sx * half, 0.004, 0.02] for sx in (-1, 1)]
        return [hull(np.array(pts))]
    if comp.handle == "tbar":  # a post with a short crossbar
        cross = 0.5 * float(np.clip(style.handle_length * 0.4, 0.015, 0.03))
        c = _centre(comp, front, cross, vertical) + [0, 0, z]
        tip = c + out_dir * min(style.handle_standoff, 0.03)
        return [arrays(cylinder(0.0045, c, tip)),
                arrays(cylinder(0.006, tip - cross * unit, tip + cross * unit + [0, 0, 0]))]
    raise ValueError(f"handle {comp.handle!r} is not one of {SHAPES}")
