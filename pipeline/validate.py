"""Stage-level checks of a composed config (counts, shard indices, input paths), run before any work.

Library dataclasses check their own fields in ``__post_init__`` (``RenderJob.views=0 must be an integer
>= 1``); these cover what only a stage has. A failure is a ``ConfigError`` naming the field, the value and
what is allowed (``episodes=0: must be an integer >= 1``).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Optional

from perception.config_checks import is_count_at_least


class ConfigError(ValueError):
    """A stage config is invalid; the message names the field (``solver.num_sims``) and what was expected."""


def check_at_least(value: Any, key: str, minimum: int) -> int:
    """``value`` of setting ``key`` as an int, if it is an integer >= ``minimum`` (a bool is not a count)."""
    if not is_count_at_least(value, minimum):
        raise ConfigError(f"{key}={value}: must be an integer >= {minimum}")
    return value


def shards_to_run(shard: Optional[int], num_shards: int) -> list[int]:
    """The shard indices a job runs: every one for ``shard=None``, else ``[shard]`` if 0 <= shard < num_shards."""
    if shard is None:
        return list(range(num_shards))
    if not is_count_at_least(shard, 0) or shard >= num_shards:
        raise ConfigError(f"shard={shard}: must be in 0..{num_shards - 1} (num_shards={num_shards}), or null "
                          "for every shard")
    return [shard]


def partnet_folder(path: Optional[str], key: str = "object.path") -> Path:
    """``path`` resolved, if it is a PartNet-Mobility folder (holds ``mobility.urdf``)."""
    if not path or not (Path(path) / "mobility.urdf").is_file():
        raise ConfigError(f"{key}={path}: not a PartNet-Mobility folder (no mobility.urdf there)")
    return Path(path).resolve()


def existing_file(path: Optional[str], key: str, what: str) -> Path:
    """``path`` if it is a file; ``what`` says what kind of file (and how to make one) in the message."""
    if not path or not Path(path).is_file():
        raise ConfigError(f"{key}={path}: no such file (expected {what})")
    return Path(path)
