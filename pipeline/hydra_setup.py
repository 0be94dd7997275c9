"""OmegaConf resolvers shared by every stage config (paths never depend on the working directory)."""
from __future__ import annotations

from pathlib import Path

from omegaconf import OmegaConf

REPO_ROOT = Path(__file__).resolve().parents[1]


def register_resolvers() -> None:
    """Register ``${repo_root:}``, ``${basename:path}`` (a path's last part, "none" if empty; a list of
    paths gives their last parts joined by "+") and ``${dirname:path}`` (its parent); idempotent."""
    if not OmegaConf.has_resolver("repo_root"):
        OmegaConf.register_new_resolver("repo_root", lambda: str(REPO_ROOT))
    if not OmegaConf.has_resolver("basename"):
        OmegaConf.register_new_resolver("basename", _basename)
    if not OmegaConf.has_resolver("dirname"):
        OmegaConf.register_new_resolver("dirname", lambda p: str(Path(str(p)).parent))


def _basename(p) -> str:
    if isinstance(p, (list, tuple)) or OmegaConf.is_list(p):
        return "+".join(_basename(q) for q in p) if len(p) else "none"
    return Path(str(p)).name if p else "none"
