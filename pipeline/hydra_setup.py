"""OmegaConf resolvers shared by every stage config (paths never depend on the working directory)."""
from __future__ import annotations

from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

REPO_ROOT = Path(__file__).resolve().parents[1]


def register_resolvers() -> None:
    """Register ``${repo_root:}`` and ``${basename:path}`` (a path's last part, "none" if empty); idempotent."""
    if not OmegaConf.has_resolver("repo_root"):
        OmegaConf.register_new_resolver("repo_root", lambda: str(REPO_ROOT))
    if not OmegaConf.has_resolver("basename"):
        OmegaConf.register_new_resolver("basename", lambda p: Path(str(p)).name if p else "none")


def dataclass_with_tuples(cls: type, values: dict) -> Any:
    """``cls(**values)`` with lists turned back into the tuples OmegaConf turned them into lists from."""
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})
