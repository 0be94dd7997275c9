"""The furniture extras of a sampled layout (issue 21): base, top, face frame, panels, handles, textures.

Plain frozen records, mesh-free; ``furniture_layout`` samples them, ``furniture_parts`` turns them into
meshes. Frame and units as in ``layout``: object frame x right, y up, z out of the front; metres.
"""
from __future__ import annotations

from dataclasses import dataclass

BASES = ("none", "plinth", "legs", "table_legs")


@dataclass(frozen=True)
class FrontStyle:
    """Extras of one compartment's front (ignored for open compartments)."""

    handle_length: float = 0.1
    """Length of a long bar or edge pull, metres (clipped to the front)."""
    handle_standoff: float = 0.035
    """How far a bar or T-bar stands off the front, metres."""


@dataclass(frozen=True)
class Style:
    """What a furnished layout adds to the plain box."""

    base: str = "none"
    """One of ``BASES``: table_legs stand beside the apron box and reach up to the top."""
    base_height: float = 0.0
    """Plinth or leg height below the body, metres."""
    leg_size: float = 0.04
    """Leg cross-section, metres."""
    leg_round: bool = False
    """Cylindrical rather than square legs."""
    plinth_recess: float = 0.04
    """How far the kick board sits behind the body's front face, metres."""
    top_overhang: float = 0.0
    """Top slab overhang on the sides and front, metres; with ``top_thickness`` 0 there is no top slab."""
    top_thickness: float = 0.0
    """Top slab thickness, metres (0: no top)."""
    frame_width: float = 0.0
    """Face-frame reach past each panel face into the openings, metres (0: no face frame)."""
    frame_thickness: float = 0.0
    """Face-frame thickness, metres."""
    overlay: bool = False
    """Fronts cover the frame (overlay) rather than sitting inside its openings (inset)."""
    overlay_fraction: float = 1.0
    """Of an overlay front: how much of the available overlap it uses, in (0, 1]."""
    panels: bool = False
    """Drawer fronts and doors carry a raised panel (colour ``panel``)."""
    fronts: tuple[FrontStyle, ...] = ()
    """One per compartment, in the layout's order."""
    row_col_edges: tuple[tuple[float, ...], ...] = ()
    """Per row (bottom first): its column edges, as ``CabinetLayout.col_edges`` (rows of a dresser differ)."""
    textures: tuple[tuple[str, str, int], ...] = ()
    """(colour key, pattern ``wood`` | ``noise``, seed) of each textured colour."""
