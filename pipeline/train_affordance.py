"""Train the PullH/PullV actionability U-Net on collected interactions (seeded, resumable, TensorBoard).

    python -m pipeline.train_affordance dataset=data/affordance/mixed_seed0
    python -m pipeline.train_affordance 'dataset=[data/affordance/mixed_seed0_n120,data/affordance/real_train_c6]'

A list of datasets trains on all their frames as one set (concatenated in the given order); they must share
the camera's optics.
"""
import dataclasses
from pathlib import Path
from typing import Any

import torch
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

import pipeline  # noqa: F401
from perception.affordance.model import UNetConfig
from perception.affordance.train import AffordanceTrainConfig
from perception.detector.dataset import check_compatible
from pipeline.files import write_config
from pipeline.schemas import schema_of
from pipeline.validate import ConfigError, check_at_least
from pipeline.hydra_setup import stage_main

UNetSchema = schema_of(UNetConfig, "UNetSchema", __name__)
AffordanceTrainSchema = schema_of(AffordanceTrainConfig, "AffordanceTrainSchema", __name__)


@dataclasses.dataclass
class TrainAffordanceSchema:
    paths: Any = MISSING
    model: UNetSchema = dataclasses.field(default_factory=UNetSchema)
    train: AffordanceTrainSchema = dataclasses.field(default_factory=AffordanceTrainSchema)
    dataset: Any = MISSING  # an interaction dataset directory, or a list of them (one training set)
    out_dir: str = MISSING
    device: str = "cpu"
    num_threads: int = 1
    progress: bool = True


ConfigStore.instance().store(name="train_affordance_schema", node=TrainAffordanceSchema)


def unet_config(cfg) -> UNetConfig:
    return UNetConfig(**OmegaConf.to_container(cfg.model, resolve=True))


def run(cfg) -> dict:
    from perception.affordance.train import COLLECT_COMMAND, train_affordance

    train_cfg = AffordanceTrainConfig(**OmegaConf.to_container(cfg.train, resolve=True))
    model_cfg = unet_config(cfg)
    datasets = [str(d) for d in cfg.dataset] if OmegaConf.is_list(cfg.dataset) else str(cfg.dataset)
    if not datasets:
        raise ConfigError("dataset=[]: give an interaction dataset directory (or a list of them)")
    # a missing, empty or mismatched dataset fails before anything is written
    check_compatible([datasets] if isinstance(datasets, str) else datasets, COLLECT_COMMAND)
    torch.set_num_threads(check_at_least(cfg.num_threads, "num_threads", 1))
    out_dir = Path(cfg.out_dir)
    write_config(cfg, out_dir, "train_config.yaml")
    summary = train_affordance(datasets, out_dir, model_cfg, train_cfg, cfg.device, cfg.progress)
    print(f"trained to step {summary['step']} in {summary['seconds']:.1f} s; checkpoint {summary['checkpoint']}")
    return summary


main = stage_main("train_affordance", run)


if __name__ == "__main__":
    main()
