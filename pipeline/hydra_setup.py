"""What every stage's command line shares: the OmegaConf resolvers (paths never depend on the working
directory) and the ``@hydra.main`` entry point."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import hydra
from omegaconf import OmegaConf

REPO_ROOT = Path(__file__).resolve().parents[1]
CONF_DIR = str(REPO_ROOT / "conf")
"""Absolute, so a stage's entry point works whether it runs as ``python -m pipeline.<stage>`` or is imported."""


def stage_main(config_name: str, run: Callable[[Any], Any]) -> Callable[[], Any]:
    """The command-line entry of a stage: ``run(cfg)`` on ``conf/<config_name>.yaml`` plus the overrides.
    ``run`` itself is Hydra's task function, so the job (and its log file) is named after the stage."""
    return hydra.main(config_path=CONF_DIR, config_name=config_name, version_base="1.3")(run)


def register_resolvers() -> None:
    """Register ``${repo_root:}``, ``${basename:path[,fallback...]}`` (a path's last part, the first
    non-empty fallback's where it is empty, else "none"; a list of paths gives their last parts joined by
    "+") and ``${dirname:path}`` (its parent); idempotent."""
    if not OmegaConf.has_resolver("repo_root"):
        OmegaConf.register_new_resolver("repo_root", lambda: str(REPO_ROOT))
    if not OmegaConf.has_resolver("basename"):
        OmegaConf.register_new_resolver("basename", _basename)
    if not OmegaConf.has_resolver("dirname"):
        OmegaConf.register_new_resolver("dirname", lambda p: str(Path(str(p)).parent))


def _basename(p, *fallbacks) -> str:
    if not p and fallbacks:
        return _basename(*fallbacks)
    if isinstance(p, (list, tuple)) or OmegaConf.is_list(p):
        return "+".join(_basename(q) for q in p) if len(p) else "none"
    return Path(str(p)).name if p else "none"
