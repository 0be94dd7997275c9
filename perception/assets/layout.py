"""Random storage-furniture layouts: the seeded, mesh-free half of the procedural generator.

Frame: PartNet-Mobility's object frame, x right, y up, z out of the front face (the generator's
``mobility.urdf`` then rotates it into the z-up world with the same fixed base joint the real files use).
Units: metres, radians.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields

import numpy as np

from perception.assets.style import Style

KINDS = ("open", "drawer", "door")
HINGES = ("left", "right", "top", "bottom")
HANDLES = ("bar", "knob", "recessed", "none")
FURNITURE_HANDLES = ("long_bar", "edge_pull", "cup", "tbar")  # shapes of ``handles.py`` (furnished layouts)
FAMILY_KIND_WEIGHTS = {
    "shelf": {"open": 1.0},
    "drawers": {"drawer": 1.0},
    "doors": {"door": 1.0},
    "mixed": {"open": 0.2, "drawer": 0.4, "door": 0.4},
    "table": {"drawer": 1.0},  # a table top on legs, 1-4 drawers side by side in the apron (furniture_layout)
    "dresser": {"drawer": 0.3, "door": 0.7},  # a row of shallow drawers on top; these weights: the rows below
}


@dataclass(frozen=True)
class GeneratorConfig:
    """Ranges the generator samples from; every (lo, hi) range is uniform."""

    family: str = "mixed"
    """One of shelf (open compartments only), drawers, doors, mixed."""
    rows: tuple[int, int] = (1, 3)
    """Inclusive range of compartment rows."""
    cols: tuple[int, int] = (1, 2)
    """Inclusive range of compartment columns."""
    width: tuple[float, float] = (0.4, 0.9)
    """Outer width (x), metres."""
    height: tuple[float, float] = (0.3, 0.8)
    """Outer height (y), metres."""
    depth: tuple[float, float] = (0.3, 0.5)
    """Outer depth (z), metres."""
    wall: tuple[float, float] = (0.012, 0.025)
    """Panel thickness, metres."""
    drawer_travel: tuple[float, float] = (0.5, 0.9)
    """Drawer joint upper limit as a fraction of the drawer's depth."""
    door_side_limit_deg: tuple[float, float] = (80.0, 150.0)
    """Upper limit of left/right-hinged doors, degrees."""
    door_flap_limit_deg: tuple[float, float] = (60.0, 90.0)
    """Upper limit of top/bottom-hinged doors, degrees."""
    hinges: tuple[str, ...] = HINGES
    """Door hinge sides to draw from."""
    handles: tuple[str, ...] = HANDLES
    """Handle shapes to draw from; furniture options add long_bar, edge_pull, cup, tbar (``handles.py``)."""
    # --- furniture randomisation (issue 21): every default is "off", so existing objects keep their bytes.
    families: tuple[str, ...] = ()
    """When non-empty, each object's family is drawn uniformly from these instead of ``family``."""
    base_probabilities: tuple[float, float] = (0.0, 0.0)
    """Chances of a plinth (recessed kick board) and of four legs under a cabinet; else no base."""
    base_height: tuple[float, float] = (0.06, 0.2)
    """Plinth or cabinet-leg height, metres (the body is raised by it)."""
    leg_size: tuple[float, float] = (0.03, 0.06)
    """Leg cross-section (square side or diameter), metres."""
    top_probability: float = 0.0
    """Chance of a countertop slab wider and deeper than the body (tables always have one)."""
    top_overhang: tuple[float, float] = (0.01, 0.06)
    """Top overhang beyond the body (and its fronts) on the sides and front, metres."""
    top_thickness: tuple[float, float] = (0.018, 0.045)
    """Top slab thickness, metres."""
    frame_probability: float = 0.0
    """Chance of a face frame (stiles and rails in front of side panels, shelves and dividers)."""
    frame_width: tuple[float, float] = (0.008, 0.03)
    """How far each stile/rail reaches past a panel face into an opening, metres."""
    frame_thickness: tuple[float, float] = (0.015, 0.025)
    """Face-frame thickness (z), metres."""
    overlay_probability: float = 0.5
    """Of a framed object: chance that the fronts overlay (cover) the frame; else they sit inset in it."""
    panel_probability: float = 0.0
    """Chance that an object's drawer fronts and doors carry a raised panel of another shade."""
    same_handle_probability: float = 0.0
    """Chance that every front of an object gets the same handle shape (as real furniture mostly has)."""
    palette_probability: float = 0.0
    """Chance of a furniture palette (white, greys, woods, saturated, two-tone) instead of random colours."""
    texture_probability: float = 0.0
    """Chance of procedural wood-grain / noise textures (PNG, map_Kd) on body, fronts and top."""
    table_width: tuple[float, float] = (0.8, 1.5)
    """Table family: width between the outer faces of the legs, metres."""
    table_depth: tuple[float, float] = (0.5, 0.85)
    """Table family: apron (body) depth, metres."""
    table_height: tuple[float, float] = (0.7, 0.78)
    """Table family: floor to the top's upper face, metres."""
    apron_height: tuple[float, float] = (0.12, 0.2)
    """Table family: height of the apron box that holds the drawers, metres."""
    table_drawers: tuple[int, int] = (1, 4)
    """Table family: inclusive range of drawers side by side."""
    dresser_drawer_row: tuple[float, float] = (0.14, 0.3)
    """Dresser family: the top drawer row's share of the inner height."""
    dresser_drawers: tuple[int, int] = (1, 3)
    """Dresser family: inclusive range of drawers in the top row."""

    @property
    def furnished(self) -> bool:
        """Whether any furniture option (or furniture handle shape) is on (then the layout carries a ``Style``)."""
        if any(h in FURNITURE_HANDLES for h in self.handles):
            return True
        return any(getattr(self, f.name) != f.default for f in fields(self) if f.name in FURNITURE_FIELDS)


@dataclass(frozen=True)
class Compartment:
    """One opening ``(x0, x1, y0, y1)`` in the front face and what closes it."""

    row: int
    col: int
    box: tuple[float, float, float, float]
    kind: str
    hinge: str | None = None
    handle: str = "none"
    handle_uv: tuple[float, float] = (0.5, 0.5)
    """Handle centre on the front, as fractions of its width (u) and height (v)."""
    limit: float = 0.0
    """Joint upper limit: metres (drawer) or radians (door)."""


@dataclass(frozen=True)
class CabinetLayout:
    """A sampled cabinet: outer size, panel thickness, compartments, colours (RGB in [0, 1])."""

    family: str
    width: float
    height: float
    depth: float
    wall: float
    compartments: tuple[Compartment, ...]
    colors: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    row_edges: tuple[float, ...] = ()
    col_edges: tuple[float, ...] = ()
    style: Style | None = None
    """Furniture extras (base, top, frame, panels, handles, textures); None: a plain box as before."""


# The fields added with the furniture randomisation: left out of a config's or layout's record while at
# their default, so meta.json files and manifest hashes of existing objects and datasets stay the same.
FURNITURE_FIELDS = ("families", "base_probabilities", "base_height", "leg_size", "top_probability", "top_overhang",
                    "top_thickness", "frame_probability", "frame_width", "frame_thickness", "overlay_probability",
                    "panel_probability", "same_handle_probability", "palette_probability", "texture_probability",
                    "table_width", "table_depth", "table_height", "apron_height", "table_drawers",
                    "dresser_drawer_row", "dresser_drawers")


def config_dict(config: GeneratorConfig) -> dict:
    """``asdict(config)`` without the furniture fields that are at their default (see ``FURNITURE_FIELDS``)."""
    out = asdict(config)
    for f in fields(config):
        if f.name in FURNITURE_FIELDS and out[f.name] == asdict(GeneratorConfig())[f.name]:
            out.pop(f.name)
    return out


def layout_dict(layout: CabinetLayout) -> dict:
    """``asdict(layout)``, without ``style`` when it is None."""
    out = asdict(layout)
    if layout.style is None:
        out.pop("style")
    return out


def _uniform(rng: np.random.Generator, lo_hi: tuple[float, float]) -> float:
    return float(rng.uniform(lo_hi[0], lo_hi[1]))


def _edges(rng: np.random.Generator, lo: float, hi: float, n: int, wall: float) -> tuple[float, ...]:
    """n cells between inner faces lo..hi separated by dividers of thickness ``wall``; jittered sizes."""
    weights = rng.uniform(0.7, 1.3, size=n)
    free = hi - lo - (n - 1) * wall
    sizes = free * weights / weights.sum()
    edges, x = [lo], lo
    for s in sizes[:-1]:
        x += s
        edges += [x, x + wall]
        x += wall
    edges.append(hi)
    return tuple(float(e) for e in edges)


def _handle_uv(rng: np.random.Generator, kind: str, hinge: str | None) -> tuple[float, float]:
    if kind == "drawer":
        return (float(rng.choice([0.5, rng.uniform(0.3, 0.7)])), float(rng.uniform(0.5, 0.85)))
    far = rng.uniform(0.82, 0.9)  # near the free edge, away from the hinge
    along = float(rng.uniform(0.3, 0.7))
    return {
        "left": (far, along),
        "right": (1 - far, along),
        "top": (along, 1 - far),
        "bottom": (along, far),
    }[hinge]


def front_compartment(config: GeneratorConfig, rng: np.random.Generator, row: int, col: int, box, kind: str,
                      depth: float, wall: float) -> Compartment:
    """A drawer or door closing ``box``: hinge, handle, handle position and joint limit drawn from ``rng``."""
    hinge = str(rng.choice(config.hinges)) if kind == "door" else None
    handle = str(rng.choice(config.handles))
    if kind == "drawer":
        limit = _uniform(rng, config.drawer_travel) * (depth - 2 * wall)
    else:
        lim = config.door_side_limit_deg if hinge in ("left", "right") else config.door_flap_limit_deg
        limit = float(np.deg2rad(_uniform(rng, lim)))
    return Compartment(row, col, box, kind, hinge, handle, _handle_uv(rng, kind, hinge), limit)


def sample_layout(config: GeneratorConfig, rng: np.random.Generator) -> CabinetLayout:
    """Draw one cabinet layout from ``config`` using only ``rng``."""
    # Furniture draws come from a child stream (spawning takes nothing from rng's own stream), so the
    # draws below stay those of a plain cabinet; without furniture options nothing is spawned at all.
    extra = rng.spawn(1)[0] if config.furnished else None
    family = str(extra.choice(config.families)) if config.families else config.family
    if family not in FAMILY_KIND_WEIGHTS:
        raise ValueError(f"object family {family!r} is not one of {sorted(FAMILY_KIND_WEIGHTS)}")
    if family in ("table", "dresser"):
        from perception.assets.furniture_layout import sample_special

        return sample_special(family, config, rng, extra)
    w, h, d = (_uniform(rng, r) for r in (config.width, config.height, config.depth))
    t = _uniform(rng, config.wall)
    nrows = int(rng.integers(config.rows[0], config.rows[1] + 1))
    ncols = int(rng.integers(config.cols[0], config.cols[1] + 1))
    ys = _edges(rng, -h / 2 + t, h / 2 - t, nrows, t)
    xs = _edges(rng, -w / 2 + t, w / 2 - t, ncols, t)
    weights = FAMILY_KIND_WEIGHTS[family]
    kinds, p = list(weights), np.array(list(weights.values()))
    cells = [(r, c) for r in range(nrows) for c in range(ncols)]
    drawn = [str(k) for k in rng.choice(kinds, size=len(cells), p=p / p.sum())]
    movable = [k for k in kinds if k != "open"]
    if movable and all(k == "open" for k in drawn):  # a drawers/doors/mixed object always has a joint
        drawn[int(rng.integers(len(cells)))] = str(rng.choice(movable))
    compartments = []
    for (r, c), kind in zip(cells, drawn):
        box = (xs[2 * c], xs[2 * c + 1], ys[2 * r], ys[2 * r + 1])
        if kind == "open":
            compartments.append(Compartment(r, c, box, "open"))
            continue
        compartments.append(front_compartment(config, rng, r, c, box, kind, d, t))
    colors = {name: tuple(float(v) for v in rng.uniform(lo, hi, size=3))
              for name, lo, hi in (("body", 0.3, 0.95), ("front", 0.2, 0.95), ("handle", 0.05, 0.6))}
    layout = CabinetLayout(family, w, h, d, t, tuple(compartments), colors, ys, xs)
    if extra is None:
        return layout
    from perception.assets.furniture_layout import restyle

    return restyle(layout, config, extra)
