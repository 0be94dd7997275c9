"""Where object i of a dataset job (``RenderJob``, ``InteractionJob``) comes from: the generator (seed
``object_seed + i``), or a real set, the real-size copy (``perception.assets.real_size``) of real folder i.

A job holds ``generator``, ``object_seed``, ``folders`` (the original real folders, or None) and
``real_size``; both kinds are written under the job's ``objects_dir`` and made once (atomic, resumable).
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

from perception.assets.generator import generate_object
from perception.assets.layout import config_dict
from perception.assets.real_size import RealSizeConfig, prepare_real_object

REAL_FIELDS = ("folders", "real_size")
"""The job fields of a real set; left out of ``job_dict`` when a job has none."""


def check_real_set(job) -> None:
    """A real set's job: ``num_objects`` is its size and there is no generator (``ValueError``)."""
    if job.folders is None:
        return
    name = type(job).__name__
    if len(job.folders) != job.num_objects:
        raise ValueError(f"{name}.num_objects={job.num_objects} must equal the {len(job.folders)} real folders")
    if job.generator is not None or getattr(job, "folder", None) is not None:
        raise ValueError(f"{name}: real folders exclude a generator and a single folder")
    if not isinstance(job.real_size, RealSizeConfig):
        raise ValueError(f"{name}.real_size={job.real_size!r}: expected a RealSizeConfig")


def job_folder(job, i: int, objects_dir: Path) -> Path:
    """Object ``i``'s PartNet-Mobility folder under ``objects_dir`` (generated or a real-size copy)."""
    if job.folders is not None:
        return prepare_real_object(job.folders[i], objects_dir, job.real_size)
    return generate_object(job.generator, job.object_seed + i, objects_dir)


def job_dict(job) -> dict:
    """``asdict(job)``, without ``REAL_FIELDS`` when the job has no real set, so the manifest (and config
    hash) of a generated job is the one it had before real sets existed; the generator's default-off
    furniture options are left out too (``layout.config_dict``)."""
    out = dataclasses.asdict(job)
    if job.folders is None:
        for key in REAL_FIELDS:
            out.pop(key)
    if getattr(job, "generator", None) is not None:
        out["generator"] = config_dict(job.generator)
    return out


def real_fields_from_dict(d: dict) -> dict:
    """The ``REAL_FIELDS`` of a ``job_dict`` as job arguments (tuple of folders, ``RealSizeConfig``)."""
    if d.get("folders") is None:
        return {}
    return {"folders": tuple(d["folders"]), "real_size": RealSizeConfig(**d["real_size"])}
