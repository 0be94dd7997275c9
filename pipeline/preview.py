"""Preview stage: a contact-sheet PNG of a rendered dataset (masks overlaid, joint axes as arrows).

    python -m pipeline.preview data/render/mixed_seed0            # writes <dataset>/preview.png
    python -m pipeline.preview dataset=<dir> max_frames=32 out=<png>
"""
from __future__ import annotations

import dataclasses
import sys
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

import pipeline  # noqa: F401  (registers ${repo_root:})
from pipeline.hydra_setup import stage_main
from pipeline.validate import check_at_least
from perception.dataset.preview import contact_sheet


@dataclasses.dataclass
class PreviewSchema:
    paths: Any = MISSING
    dataset: str = MISSING
    out: Optional[str] = None
    max_frames: int = 16
    columns: int = 4


ConfigStore.instance().store(name="preview_schema", node=PreviewSchema)


def run(cfg) -> dict:
    """Write the contact sheet; ``out`` defaults to ``<dataset>/preview.png``."""
    from perception.detector.dataset import read_manifest  # imports torch: only when run

    read_manifest(cfg.dataset)
    check_at_least(cfg.max_frames, "max_frames", 1)
    check_at_least(cfg.columns, "columns", 1)
    out = cfg.out or f"{cfg.dataset}/preview.png"
    path = contact_sheet(cfg.dataset, out, cfg.max_frames, cfg.columns)
    print(f"contact sheet: {path}")
    return {"png": str(path)}


main = stage_main("preview", run)


if __name__ == "__main__":
    # ``python -m pipeline.preview <dataset>``: a bare first argument is the dataset folder.
    if len(sys.argv) > 1 and "=" not in sys.argv[1] and not sys.argv[1].startswith("-"):
        sys.argv[1] = f"dataset={sys.argv[1]}"
    main()
