"""Train the OPD-style part detector on a render-stage dataset (seeded, resumable, TensorBoard, tqdm).

    python -m pipeline.train_detector dataset=data/render/det_train
    python -m pipeline.train_detector dataset=<dir> model=rcnn_r50 device=cuda train.batch_size=16
    tensorboard --logdir data/detector

Rerunning with the same out_dir resumes from its latest checkpoint (same step, optimizer and RNG state).
"""
# No ``from __future__ import annotations``: Hydra/OmegaConf read the schema annotations at runtime.
import dataclasses
import logging
from pathlib import Path
from typing import Any

import hydra
import torch
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

import pipeline  # noqa: F401  (registers ${repo_root:})
from pipeline.files import write_config
from pipeline.schemas import ModelSchema, model_config, schema_of
from perception.detector.config import TrainConfig

log = logging.getLogger(__name__)


TrainSchema = schema_of(TrainConfig, "TrainSchema", __name__)


@dataclasses.dataclass
class TrainDetectorSchema:
    paths: Any = MISSING
    model: ModelSchema = MISSING
    train: TrainSchema = dataclasses.field(default_factory=TrainSchema)
    dataset: str = MISSING
    out_dir: str = MISSING
    device: str = "cpu"
    num_threads: int = 0
    progress: bool = True


def register_schemas() -> None:
    """Register the stage schema (typos in overrides fail) (``${basename:}`` comes from pipeline.hydra_setup)."""
    ConfigStore.instance().store(name="train_detector_schema", node=TrainDetectorSchema)


register_schemas()


def run(cfg) -> dict:
    """Train up to ``train.steps`` (resuming from ``out_dir``); returns the training summary."""
    from perception.detector.train import train_detector

    if int(cfg.num_threads) > 0:
        torch.set_num_threads(int(cfg.num_threads))
    out_dir = Path(cfg.out_dir)
    write_config(cfg, out_dir, "train_config.yaml")
    train_cfg = TrainConfig(**OmegaConf.to_container(cfg.train, resolve=True))
    summary = train_detector(cfg.dataset, out_dir, model_config(cfg.model), train_cfg, cfg.device, cfg.progress)
    print(f"trained to step {summary['step']} in {summary['seconds']:.1f} s; checkpoint {summary['checkpoint']}")
    return summary


CONF_DIR = str(Path(__file__).resolve().parents[1] / "conf")


@hydra.main(config_path=CONF_DIR, config_name="train_detector", version_base="1.3")
def main(cfg) -> None:
    run(cfg)


if __name__ == "__main__":
    main()
