"""Furniture layouts (issue 21): the table and dresser families, and the ``Style`` of a furnished layout.

Only reached when a ``GeneratorConfig`` furniture option is on (or the family is table/dresser), so plain
cabinets keep their draws. ``restyle`` draws only from its own (child) stream. Frame and units as in
``layout``: object frame x right, y up, z out of the front; metres, radians.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from perception.assets.layout import (FAMILY_KIND_WEIGHTS, CabinetLayout, GeneratorConfig, _edges,
                                      _uniform, front_compartment)
from perception.assets.style import FrontStyle, Style

# Base colours (RGB in [0, 1]) of real furniture finishes; each object jitters its pick a little.
PALETTES = {
    "white": (0.9, 0.9, 0.88), "light_grey": (0.72, 0.72, 0.72), "dark_grey": (0.28, 0.28, 0.3),
    "black": (0.08, 0.08, 0.08), "light_wood": (0.78, 0.62, 0.42), "mid_wood": (0.55, 0.36, 0.2),
    "dark_wood": (0.28, 0.17, 0.1), "cream": (0.9, 0.85, 0.72),
}
HANDLE_FINISHES = {"steel": (0.72, 0.72, 0.74), "black": (0.05, 0.05, 0.05), "brass": (0.72, 0.56, 0.26),
                   "bronze": (0.35, 0.25, 0.15)}
WOODS = ("light_wood", "mid_wood", "dark_wood")


def _edges_sized(lo: float, hi: float, shares: list[float], wall: float) -> tuple[float, ...]:
    """Cells between lo..hi with the given shares of the free length, separated by ``wall`` dividers."""
    free = hi - lo - (len(shares) - 1) * wall
    edges, x = [lo], lo
    for s in shares[:-1]:
        x += free * s
        edges += [x, x + wall]
        x += wall
    edges.append(hi)
    return tuple(float(e) for e in edges)


def _colors(rng: np.random.Generator) -> dict[str, tuple[float, float, float]]:
    """Random colours of every part group, as a plain layout draws them plus the furniture groups."""
    c = {name: tuple(float(v) for v in rng.uniform(lo, hi, size=3))
         for name, lo, hi in (("body", 0.3, 0.95), ("front", 0.2, 0.95), ("handle", 0.05, 0.6))}
    return c


def sample_special(family: str, config: GeneratorConfig, rng: np.random.Generator,
                   extra: np.random.Generator | None) -> CabinetLayout:
    """A table (apron with drawers under a top on legs) or a dresser (shallow drawers over doors)."""
    extra = rng.spawn(1)[0] if extra is None else extra
    t = _uniform(rng, config.wall)
    table = None
    if family == "table":
        size = _uniform(rng, config.leg_size)
        w = _uniform(rng, config.table_width) - 2 * size  # the apron box sits between the legs
        h, d = _uniform(rng, config.apron_height), _uniform(rng, config.table_depth)
        n = int(rng.integers(config.table_drawers[0], config.table_drawers[1] + 1))
        ys = (-h / 2 + t, h / 2 - t)
        rows = [_edges(rng, -w / 2 + t, w / 2 - t, n, t)]
        kinds = [["drawer"] * n]
        top_t = _uniform(rng, config.top_thickness)
        table = (max(0.2, _uniform(rng, config.table_height) - h - top_t), size, top_t)
    else:
        w, h, d = (_uniform(rng, r) for r in (config.width, config.height, config.depth))
        h = max(h, 0.45)  # room for a drawer row above doors
        lower = int(rng.integers(1, max(1, config.rows[1] - 1) + 1))
        top_share = _uniform(rng, config.dresser_drawer_row)
        shares = [(1 - top_share) / lower] * lower + [top_share]
        ys = _edges_sized(-h / 2 + t, h / 2 - t, shares, t)
        ncols = int(rng.integers(config.cols[0], config.cols[1] + 1))
        ntop = int(rng.integers(config.dresser_drawers[0], config.dresser_drawers[1] + 1))
        rows = [_edges(rng, -w / 2 + t, w / 2 - t, ncols, t) for _ in range(lower)]
        rows.append(_edges(rng, -w / 2 + t, w / 2 - t, ntop, t))
        weights = FAMILY_KIND_WEIGHTS["dresser"]
        p = np.array(list(weights.values()))
        kinds = [[str(k) for k in rng.choice(list(weights), size=ncols, p=p / p.sum())] for _ in range(lower)]
        kinds.append(["drawer"] * ntop)
    compartments = []
    for r, (xs, row_kinds) in enumerate(zip(rows, kinds)):
        for c, kind in enumerate(row_kinds):
            box = (xs[2 * c], xs[2 * c + 1], ys[2 * r], ys[2 * r + 1])
            compartments.append(front_compartment(config, rng, r, c, box, kind, d, t))
    layout = CabinetLayout(family, w, h, d, t, tuple(compartments), _colors(rng), ys, rows[0])
    return restyle(layout, config, extra, tuple(rows), table)


def _jitter(rng: np.random.Generator, rgb, amount: float = 0.04) -> tuple[float, float, float]:
    return tuple(float(v) for v in np.clip(np.asarray(rgb) + rng.uniform(-amount, amount, 3), 0.0, 1.0))


def _palette(rng: np.random.Generator) -> dict[str, tuple[float, float, float]]:
    """Body/front/handle colours from a real finish: one finish, two-tone, or a saturated paint."""
    names = list(PALETTES)
    body = str(rng.choice(names))
    style = rng.random()
    if style < 0.6:
        front = body
    elif style < 0.85:
        front = str(rng.choice(names))
    else:
        front = None
    out = {"body": _jitter(rng, PALETTES[body])}
    if front is None:  # a saturated paint (HSV with high saturation)
        import colorsys

        out["front"] = tuple(float(v) for v in colorsys.hsv_to_rgb(rng.random(), rng.uniform(0.5, 0.9),
                                                                   rng.uniform(0.45, 0.9)))
    else:
        out["front"] = _jitter(rng, PALETTES[front])
    out["handle"] = _jitter(rng, HANDLE_FINISHES[str(rng.choice(list(HANDLE_FINISHES)))], 0.03)
    return out


def restyle(layout: CabinetLayout, config: GeneratorConfig, rng: np.random.Generator,
            row_col_edges: tuple | None = None, table: tuple[float, float, float] | None = None) -> CabinetLayout:
    """``layout`` with a sampled ``Style`` (and furniture colours), drawn only from ``rng``.

    table: (leg height, leg size, top thickness) of the table family, whose legs and top are not optional."""
    base, base_h, size = "none", 0.0, _uniform(rng, config.leg_size)
    u = rng.random()
    if table is not None:
        base, base_h, size = "table_legs", table[0], table[1]
    elif u < config.base_probabilities[0]:
        base, base_h = "plinth", _uniform(rng, config.base_height)
    elif u < sum(config.base_probabilities):
        base, base_h = "legs", _uniform(rng, config.base_height)
    leg_round = bool(rng.random() < 0.35)
    recess = float(rng.uniform(0.02, 0.07))
    has_top = table is not None or rng.random() < config.top_probability
    top_t = (table[2] if table is not None else _uniform(rng, config.top_thickness)) if has_top else 0.0
    overhang = _uniform(rng, config.top_overhang) if has_top else 0.0
    framed = rng.random() < config.frame_probability
    frame_w = _uniform(rng, config.frame_width) if framed else 0.0
    smallest = min(min(c.box[1] - c.box[0], c.box[3] - c.box[2]) for c in layout.compartments)
    frame_w = min(frame_w, 0.15 * smallest)  # the opening keeps >= 70% of the smallest cell
    frame_t = _uniform(rng, config.frame_thickness) if framed else 0.0
    overlay = bool(framed and rng.random() < config.overlay_probability)
    overlay_fraction = float(rng.uniform(0.4, 1.0))
    panels = bool(rng.random() < config.panel_probability)
    compartments = list(layout.compartments)
    if rng.random() < config.same_handle_probability:
        handle = str(rng.choice(config.handles))
        compartments = [c if c.kind == "open" else dataclasses.replace(c, handle=handle) for c in compartments]
    fronts = tuple(FrontStyle(float(rng.uniform(0.08, 0.5)), float(rng.uniform(0.025, 0.045))) for _ in compartments)
    colors = dict(layout.colors)
    if rng.random() < config.palette_probability:
        colors |= _palette(rng)
    shade = float(rng.uniform(0.8, 1.15))
    colors |= {"panel": tuple(float(min(1.0, v * shade)) for v in colors["front"]),
               "top": colors["body"] if rng.random() < 0.6 else _jitter(rng, PALETTES[str(rng.choice(WOODS))]),
               "leg": colors["body"] if rng.random() < 0.7 else _jitter(rng, PALETTES["black"]),
               "frame": colors["body"]}
    textures = ()
    if rng.random() < config.texture_probability:
        woody = rng.random() < 0.75
        textures = tuple((key, "wood" if woody else "noise", int(rng.integers(2**31)))
                         for key in ("body", "front", "top", "leg", "frame", "panel"))
    if row_col_edges is None:
        row_col_edges = (layout.col_edges,) * (len(layout.row_edges) // 2)
    style = Style(base, base_h, size, leg_round, recess, overhang, top_t, frame_w, frame_t, overlay,
                  overlay_fraction, panels, fronts, row_col_edges, textures)
    return dataclasses.replace(layout, compartments=tuple(compartments), colors=colors, style=style)
