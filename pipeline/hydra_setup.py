"""OmegaConf resolvers shared by every stage config (paths never depend on the working directory)."""
from __future__ import annotations

import dataclasses
import os
import typing
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

REPO_ROOT = Path(__file__).resolve().parents[1]


def register_resolvers() -> None:
    """Register ``${repo_root:}`` and ``${basename:path}`` (a path's last part, "none" if empty; a list of
    paths gives their last parts joined by "+"); idempotent."""
    if not OmegaConf.has_resolver("repo_root"):
        OmegaConf.register_new_resolver("repo_root", lambda: str(REPO_ROOT))
    if not OmegaConf.has_resolver("basename"):
        OmegaConf.register_new_resolver("basename", _basename)


def _basename(p) -> str:
    if isinstance(p, (list, tuple)) or OmegaConf.is_list(p):
        return "+".join(_basename(q) for q in p) if len(p) else "none"
    return Path(str(p)).name if p else "none"


def dataclass_with_tuples(cls: type, values: dict) -> Any:
    """``cls(**values)`` with lists turned back into the tuples OmegaConf turned them into lists from."""
    return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in values.items()})


def schema_of(cls: type, name: str, module: str, extra: tuple = ()) -> type:
    """A mutable Hydra schema named ``name`` with the fields and defaults of library dataclass ``cls``
    (defaults stay in the library), preceded by ``extra`` (name, type, field) specs.

    ``module`` must be the module that keeps the schema as an attribute of that name, so pickling (joblib
    workers) finds it by reference. Real type hints are used: string annotations break in those workers.
    """
    fields, hints = list(extra), typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        d = f.default
        default = (dataclasses.field(default_factory=lambda d=d: list(d)) if isinstance(d, tuple)
                   else dataclasses.field(default=d))
        fields.append((f.name, hints[f.name], default))
    schema = dataclasses.make_dataclass(name, fields)
    schema.__module__ = module
    return schema


def write_config(cfg, out_dir: Path, name: str) -> None:
    """Write the resolved ``cfg`` as ``out_dir/name`` atomically (temp name, then rename)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = out_dir / f".{name}.tmp-{os.getpid()}"
    tmp.write_text(OmegaConf.to_yaml(cfg, resolve=True))
    os.replace(tmp, out_dir / name)
