"""Random storage-furniture layouts: the seeded, mesh-free half of the procedural generator.

Frame: PartNet-Mobility's object frame, x right, y up, z out of the front face (the generator's
``mobility.urdf`` then rotates it into the z-up world with the same fixed base joint the real files use).
Units: metres, radians.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

KINDS = ("open", "drawer", "door")
HINGES = ("left", "right", "top", "bottom")
HANDLES = ("bar", "knob", "recessed", "none")
FAMILY_KIND_WEIGHTS = {
    "shelf": {"open": 1.0},
    "drawers": {"drawer": 1.0},
    "doors": {"door": 1.0},
    "mixed": {"open": 0.2, "drawer": 0.4, "door": 0.4},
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
    """Handle shapes to draw from."""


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


def sample_layout(config: GeneratorConfig, rng: np.random.Generator) -> CabinetLayout:
    """Draw one cabinet layout from ``config`` using only ``rng``."""
    if config.family not in FAMILY_KIND_WEIGHTS:
        raise ValueError(f"object family {config.family!r} is not one of {sorted(FAMILY_KIND_WEIGHTS)}")
    w, h, d = (_uniform(rng, r) for r in (config.width, config.height, config.depth))
    t = _uniform(rng, config.wall)
    nrows = int(rng.integers(config.rows[0], config.rows[1] + 1))
    ncols = int(rng.integers(config.cols[0], config.cols[1] + 1))
    ys = _edges(rng, -h / 2 + t, h / 2 - t, nrows, t)
    xs = _edges(rng, -w / 2 + t, w / 2 - t, ncols, t)
    weights = FAMILY_KIND_WEIGHTS[config.family]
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
        hinge = str(rng.choice(config.hinges)) if kind == "door" else None
        handle = str(rng.choice(config.handles))
        if kind == "drawer":
            limit = _uniform(rng, config.drawer_travel) * (d - 2 * t)
        else:
            lim = config.door_side_limit_deg if hinge in ("left", "right") else config.door_flap_limit_deg
            limit = float(np.deg2rad(_uniform(rng, lim)))
        compartments.append(Compartment(r, c, box, kind, hinge, handle, _handle_uv(rng, kind, hinge), limit))
    colors = {name: tuple(float(v) for v in rng.uniform(lo, hi, size=3))
              for name, lo, hi in (("body", 0.3, 0.95), ("front", 0.2, 0.95), ("handle", 0.05, 0.6))}
    return CabinetLayout(config.family, w, h, d, t, tuple(compartments), colors, ys, xs)
