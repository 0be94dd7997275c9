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
from pipeline.hydra_setup import schema_of, write_config
from perception.detector.config import DetectorConfig, NoiseConfig, TrainConfig
from perception.detector.refine import RefineConfig

log = logging.getLogger(__name__)


ModelSchema = schema_of(DetectorConfig, "ModelSchema", __name__, (("name", str, dataclasses.field(default=MISSING)),))
TrainSchema = schema_of(TrainConfig, "TrainSchema", __name__)
NoiseSchema = schema_of(NoiseConfig, "NoiseSchema", __name__)
RefineSchema = schema_of(RefineConfig, "RefineSchema", __name__)


def refine_config(node) -> RefineConfig:
    """The library ``RefineConfig`` of a composed ``refine`` node (a dict or DictConfig; None: defaults)."""
    values = {} if node is None else (node if isinstance(node, dict) else OmegaConf.to_container(node, resolve=True))
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in dict(values).items()}  # handle_offset
    return RefineConfig(**(dataclasses.asdict(RefineConfig()) | values))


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


def model_config(cfg) -> DetectorConfig:
    """The library ``DetectorConfig`` of the composed ``model`` group (its ``name`` is only a label)."""
    values = OmegaConf.to_container(cfg.model, resolve=True)
    values.pop("name", None)
    return DetectorConfig(**values)


def run(cfg) -> dict:
    """Train up to ``train.steps`` (resuming from ``out_dir``); returns the training summary."""
    from perception.detector.train import train_detector

    if int(cfg.num_threads) > 0:
        torch.set_num_threads(int(cfg.num_threads))
    out_dir = Path(cfg.out_dir)
    write_config(cfg, out_dir, "train_config.yaml")
    train_cfg = TrainConfig(**OmegaConf.to_container(cfg.train, resolve=True))
    summary = train_detector(cfg.dataset, out_dir, model_config(cfg), train_cfg, cfg.device, cfg.progress)
    print(f"trained to step {summary['step']} in {summary['seconds']:.1f} s; checkpoint {summary['checkpoint']}")
    return summary


CONF_DIR = str(Path(__file__).resolve().parents[1] / "conf")


@hydra.main(config_path=CONF_DIR, config_name="train_detector", version_base="1.3")
def main(cfg) -> None:
    run(cfg)


if __name__ == "__main__":
    main()
