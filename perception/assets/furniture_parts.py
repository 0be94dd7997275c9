"""Meshes of a furnished layout (one with a ``Style``): body with base, top and face frame; fronts inset or
overlay, with panels and the furniture handles.

Object frame (x right, y up, z out of the front), metres. Every part is one convex box or cylinder (its
own OBJ file). Fronts and drawer boxes keep clear of the frame when they move: a framed drawer box is
narrower than the frame opening, inset fronts sit in the opening with a ``GAP``, overlay fronts lie in
front of the frame (``tests/unit/test_furniture_generator.py`` sweeps the joints to their limits).
"""
from __future__ import annotations

import numpy as np

from perception.assets.generator import CLEARANCE, GAP, HINGE_AXES, carcass_parts, drawer_box, handle_mesh, hinge_origin
from perception.assets.handles import SHAPES, handle_pieces
from perception.assets.layout import CabinetLayout, Compartment
from perception.assets.obj_writer import TriMesh
from perception.assets.primitives import arrays, box, cylinder

PANEL_THICKNESS = 0.004  # m, how far a front's raised panel stands proud


def front_depths(lay: CabinetLayout) -> tuple[float, float]:
    """(back, outer) z of the fronts: in the openings (no frame), in the frame (inset) or on it (overlay)."""
    s, d, t = lay.style, lay.depth / 2, lay.wall
    if s.frame_width == 0.0:
        return d - t, d
    if s.overlay:
        return d + s.frame_thickness, d + s.frame_thickness + t
    return d + s.frame_thickness - max(s.frame_thickness, t), d + s.frame_thickness


def front_rect(lay: CabinetLayout, comp: Compartment) -> tuple[float, float, float, float]:
    """The front ``(x0, x1, y0, y1)`` closing ``comp.box``."""
    s, t = lay.style, lay.wall
    x0, x1, y0, y1 = comp.box
    if s.frame_width == 0.0:
        return x0 + GAP, x1 - GAP, y0 + GAP, y1 - GAP
    if not s.overlay:
        m = s.frame_width + GAP
        return x0 + m, x1 - m, y0 + m, y1 - m
    outer_x, outer_y = lay.width / 2 - t, lay.height / 2 - t

    def reach(edge: float, outer: float) -> float:  # interior edges share the divider with a neighbour
        room = t - GAP if abs(abs(edge) - outer) < 1e-9 else t / 2 - GAP
        return s.overlay_fraction * room

    return x0 - reach(x0, outer_x), x1 + reach(x1, outer_x), y0 - reach(y0, outer_y), y1 + reach(y1, outer_y)


def _frame(lay: CabinetLayout) -> list[tuple[str, TriMesh, str]]:
    """Stiles (outer ones full height, inner ones per row) and full-width rails, in front of the body."""
    s, t = lay.style, lay.wall
    w, h, d, f = lay.width / 2, lay.height / 2, lay.depth / 2, s.frame_width
    z0, z1 = d, d + s.frame_thickness
    ys = lay.row_edges
    parts = [("frame_stile", box((-w, -h, z0), (-w + t + f, h, z1))),
             ("frame_stile", box((w - t - f, -h, z0), (w, h, z1)))]
    bounds = [(-h, ys[0] + f)] + [(ys[2 * r + 1] - f, ys[2 * r + 2] + f) for r in range(len(ys) // 2 - 1)]
    bounds.append((ys[-1] - f, h))
    parts += [("frame_rail", box((-w + t + f, lo, z0), (w - t - f, hi, z1))) for lo, hi in bounds]
    for r, xs in enumerate(s.row_col_edges):
        for c in range(len(xs) // 2 - 1):
            parts.append(("frame_stile", box((xs[2 * c + 1] - f, ys[2 * r] + f, z0),
                                             (xs[2 * c + 2] + f, ys[2 * r + 1] - f, z1))))
    return [(name, mesh, "frame") for name, mesh in parts]


def _base_and_top(lay: CabinetLayout) -> list[tuple[str, TriMesh, str]]:
    s = lay.style
    w, h, d = lay.width / 2, lay.height / 2, lay.depth / 2
    parts = []
    bottom = -h - s.base_height
    if s.base == "plinth":
        parts.append(("plinth", box((-w + 0.005, bottom, -d + 0.005), (w - 0.005, -h, d - s.plinth_recess)), "leg"))
    elif s.base in ("legs", "table_legs"):
        a = s.leg_size
        if s.base == "legs":  # under the body's corners
            xs, zs, top = (-w, w - a), (-d, d - a), -h
        else:  # beside the apron box, up to the top
            xs, zs, top = (-w - a, w), (-d, d - a), h
        for x in xs:
            for z in zs:
                lo, hi = np.array([x, bottom, z]), np.array([x + a, top, z + a])
                if s.leg_round:
                    c = (lo + hi) / 2
                    mesh = arrays(cylinder(a / 2, np.array([c[0], bottom, c[2]]), np.array([c[0], top, c[2]]), 16))
                else:
                    mesh = box(lo, hi)
                parts.append(("leg", mesh, "leg"))
    if s.top_thickness > 0.0:
        side = w + (s.leg_size if s.base == "table_legs" else 0.0) + s.top_overhang
        front = front_depths(lay)[1] + (PANEL_THICKNESS if s.panels else 0.0) + s.top_overhang
        parts.append(("countertop", box((-side, h, -d), (side, h + s.top_thickness, front)), "top"))
    return parts


def body_parts(lay: CabinetLayout) -> list[tuple[str, TriMesh, str]]:
    """(name, mesh, colour key) of every part of the fixed body link."""
    out = [(name, mesh, "body") for name, mesh in carcass_parts(lay, lay.style.row_col_edges)]
    if lay.style.frame_width > 0.0:
        out += _frame(lay)
    return out + _base_and_top(lay)


def moving_parts(lay: CabinetLayout, comp: Compartment, index: int) -> tuple[list[tuple[str, TriMesh, str]], np.ndarray, tuple]:
    """(parts as (name, mesh, colour)), joint origin (3,), axis (3,) of compartment ``index`` (a drawer or door)."""
    s, d, t = lay.style, lay.depth / 2, lay.wall
    x0, x1, y0, y1 = comp.box
    zb_front, zf = front_depths(lay)
    front = front_rect(lay, comp)
    fx0, fx1, fy0, fy1 = front
    parts: list[tuple[str, TriMesh, str]] = []
    name = "drawer_front" if comp.kind == "drawer" else "cabinet_door_surface"
    parts.append((name, box((fx0, fy0, zb_front), (fx1, fy1, zf)), "front"))
    face = zf
    if s.panels:
        p = min(0.05, 0.15 * min(fx1 - fx0, fy1 - fy0))
        parts.append(("panel", box((fx0 + p, fy0 + p, zf), (fx1 - p, fy1 - p, zf + PANEL_THICKNESS)), "panel"))
        face = zf + PANEL_THICKNESS
    if comp.kind == "drawer":
        parts += drawer_box(x0, x1, y0, y1, CLEARANCE + s.frame_width, min(t, 0.012), -d + t + CLEARANCE, zb_front)
        origin, axis = np.array([(x0 + x1) / 2, (y0 + y1) / 2, zf]), (0, 0, 1)
    else:
        origin = hinge_origin(front, comp.hinge, zf)
        axis = HINGE_AXES[comp.hinge]
    if comp.handle in SHAPES:
        parts += [("handle", mesh, "handle") for mesh in handle_pieces(comp, s.fronts[index], front, face)]
    else:
        handle = handle_mesh(comp, front, face)
        if handle is not None:
            parts.append(("handle", handle, "handle"))
    return parts, origin, axis
