"""PartNet-Mobility-format assets: a typed description, a loader with named errors, and a generator."""
from perception.assets.description import (
    AssetError,
    Geometry,
    Joint,
    Link,
    ObjectDescription,
    Visual,
)
from perception.assets.loader import load_partnet_mobility

__all__ = [
    "AssetError",
    "Geometry",
    "Joint",
    "Link",
    "ObjectDescription",
    "Visual",
    "load_partnet_mobility",
]
