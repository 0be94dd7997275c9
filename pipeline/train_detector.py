"""Train the OPD-style part detector on a render-stage dataset (seeded, resumable, TensorBoard, tqdm).

    python -m pipeline.train_detector dataset=data/render/det_train
    python -m pipeline.train_detector 'dataset=[data/render/det_train,data/render/real_train]'  # several, as one set
    python -m pipeline.train_detector dataset=<dir> model=rcnn_r50 device=cuda train.batch_size=16
    tensorboard --logdir data/detector

A list of datasets trains on all their frames as one set (concatenated in the given order; one dataset gives
the same batches as ``dataset=<dir>``); they must share the camera optics (size, field of view, near/far),
and the motion-type prior counts all of them. The default out_dir joins their names with "+".

Rerunning with the same out_dir resumes from its latest checkpoint (same step, optimizer and RNG state); the
dataset list must be the same (the checkpoints record their config hashes).
"""
# No ``from __future__ import annotations``: Hydra/OmegaConf read the schema annotations at runtime.
import dataclasses
import logging
from pathlib import Path
from typing import Any

import torch
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

import pipeline  # noqa: F401  (registers ${repo_root:})
from pipeline.files import write_config
from pipeline.schemas import ModelSchema, model_config, schema_of
from pipeline.hydra_setup import stage_main
from pipeline.validate import ConfigError, check_at_least
from perception.detector.config import TrainConfig
from perception.detector.dataset import check_compatible

log = logging.getLogger(__name__)


TrainSchema = schema_of(TrainConfig, "TrainSchema", __name__)


@dataclasses.dataclass
class TrainDetectorSchema:
    paths: Any = MISSING
    model: ModelSchema = MISSING
    train: TrainSchema = dataclasses.field(default_factory=TrainSchema)
    dataset: Any = MISSING  # a render-stage directory, or a list of them (one training set)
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

    train_cfg = TrainConfig(**OmegaConf.to_container(cfg.train, resolve=True))
    model_cfg = model_config(cfg.model)
    datasets = [str(d) for d in cfg.dataset] if OmegaConf.is_list(cfg.dataset) else str(cfg.dataset)
    if not datasets:
        raise ConfigError("dataset=[]: give a render-stage directory (or a list of them)")
    # a missing, empty or mismatched dataset fails before anything is written
    check_compatible([datasets] if isinstance(datasets, str) else datasets)
    if check_at_least(cfg.num_threads, "num_threads", 0) > 0:
        torch.set_num_threads(int(cfg.num_threads))
    out_dir = Path(cfg.out_dir)
    write_config(cfg, out_dir, "train_config.yaml")
    summary = train_detector(datasets, out_dir, model_cfg, train_cfg, cfg.device, cfg.progress)
    print(f"trained to step {summary['step']} in {summary['seconds']:.1f} s; checkpoint {summary['checkpoint']}")
    return summary


main = stage_main("train_detector", run)


if __name__ == "__main__":
    main()
