"""What every stage writes and reads back: atomic files, resumable episode logs, the config hash, checkpoints.

Stages share these instead of each other's internals. Writes go to a temporary name in the same folder and
are renamed in one step, so a killed job leaves the old file or the new one, never half of one.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

# The one config hash: sha256 of the sorted JSON, cut to ``length`` hex digits. It lives in perception because
# the dataset manifests use it too and perception may not import pipeline.
from perception.config_checks import strict_dumps
from perception.dataset.shards import config_hash

__all__ = ["config_hash", "config_fingerprint", "write_text_atomic", "write_json_atomic", "json_line",
           "write_config", "load_records", "prepare_run_dir", "resolve_checkpoint"]

NOT_FINGERPRINTED = ("progress", "resume", "paths", "episodes")
"""Settings that do not change episode i's numbers: display, resuming, paths, and the episode count (episode i
depends only on (seed, i), so ``episodes=200`` into a 100-episode run dir runs only 100 more)."""

TRAINING_COMMAND = {"detector": "pipeline.train_detector", "affordance": "pipeline.train_affordance"}
"""The stage that trains each kind of model (named in the error for a missing checkpoint)."""


def config_fingerprint(resolved: dict[str, Any], exclude: tuple[str, ...] = ()) -> str:
    """The hash that keys an episode log: every setting of ``resolved`` but ``NOT_FINGERPRINTED`` and ``exclude``."""
    return config_hash({k: v for k, v in resolved.items() if k not in NOT_FINGERPRINTED + tuple(exclude)})


def write_text_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` (flushed to disk), creating its folder; returns ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp.{os.getpid()}")
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return path


def write_json_atomic(path: Path, value: Any, indent: int | None = 2) -> Path:
    """Write ``value`` as strict JSON (NaN and infinities refused) with a trailing newline; returns ``path``."""
    return write_text_atomic(path, strict_dumps(value, indent=indent) + "\n")


def json_line(record: dict[str, Any]) -> str:
    """One line of an episode log (``episodes.jsonl``): ``record`` as strict JSON plus a newline."""
    return strict_dumps(record) + "\n"


def write_config(cfg, out_dir: Path, name: str) -> Path:
    """Write the resolved ``cfg`` as ``out_dir/name`` (YAML), so every result can be traced to its inputs."""
    return write_text_atomic(Path(out_dir) / name, OmegaConf.to_yaml(cfg, resolve=True))


def load_records(path: Path, fingerprint: str) -> dict[int, dict[str, Any]]:
    """Finished episodes of ``path`` (JSON lines) recorded under ``fingerprint``, by episode; a torn last line
    (a job killed mid-write) is ignored."""
    finished: dict[int, dict[str, Any]] = {}
    if not path.exists():
        return finished
    for line in path.read_text().splitlines():
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue
        if record.get("fingerprint") == fingerprint and record.get("episode", -1) >= 0:
            finished[record["episode"]] = record
    return finished


def prepare_run_dir(out: Path, cfg, fingerprint: str, resume: bool, config_file: str = "config.yaml",
                    episodes_file: str = "episodes.jsonl") -> dict[int, dict[str, Any]]:
    """Write the resolved ``cfg`` into ``out`` and return the episodes an earlier run there finished.

    The log is rewritten with only the records kept (all of them dropped unless ``resume``), so nothing is
    ever appended to a torn line or to another config's records.
    """
    out.mkdir(parents=True, exist_ok=True)
    write_config(cfg, out, config_file)
    finished = load_records(out / episodes_file, fingerprint) if resume else {}
    write_text_atomic(out / episodes_file, "".join(json_line({**finished[i], "fingerprint": fingerprint})
                                                   for i in sorted(finished)))
    return finished


def resolve_checkpoint(path: str | Path, kind: str, key: str = "checkpoint") -> Path:
    """``path`` if it is a checkpoint file, the latest ``checkpoints/step_*.pt`` if it is a training run dir.

    kind: "detector" or "affordance" (the error names it and the command that trains one); key: the
    setting ``path`` came from, as the user wrote it.
    """
    from perception.checkpoint_io import latest_checkpoint

    p = Path(path)
    if p.is_file():
        return p
    if p.is_dir():
        found = latest_checkpoint(p)
        if found is not None:
            return found
        raise FileNotFoundError(f"{key}={path}: a directory without checkpoints/step_*.pt (expected a {kind} "
                                "training run dir)")
    raise FileNotFoundError(f"{key}={path}: no such file or training run directory (train a {kind} with "
                            f"`python -m {TRAINING_COMMAND[kind]}`, or pass {key}=<step_XXXXXXX.pt>)")
