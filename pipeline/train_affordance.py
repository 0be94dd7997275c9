"""Train the PullH/PullV actionability U-Net on collected interactions (seeded, resumable, TensorBoard).

    python -m pipeline.train_affordance dataset=data/affordance/mixed_seed0
"""
import dataclasses
from pathlib import Path
from typing import Any

import hydra
import torch
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

import pipeline  # noqa: F401
from perception.affordance.model import UNetConfig
from perception.affordance.train import AffordanceTrainConfig
from pipeline.files import write_config
from pipeline.schemas import schema_of

UNetSchema = schema_of(UNetConfig, "UNetSchema", __name__)
AffordanceTrainSchema = schema_of(AffordanceTrainConfig, "AffordanceTrainSchema", __name__)


@dataclasses.dataclass
class TrainAffordanceSchema:
    paths: Any = MISSING
    model: UNetSchema = dataclasses.field(default_factory=UNetSchema)
    train: AffordanceTrainSchema = dataclasses.field(default_factory=AffordanceTrainSchema)
    dataset: str = MISSING
    out_dir: str = MISSING
    device: str = "cpu"
    num_threads: int = 1
    progress: bool = True


ConfigStore.instance().store(name="train_affordance_schema", node=TrainAffordanceSchema)


def unet_config(cfg) -> UNetConfig:
    return UNetConfig(**OmegaConf.to_container(cfg.model, resolve=True))


def run(cfg) -> dict:
    from perception.affordance.train import train_affordance

    torch.set_num_threads(int(cfg.num_threads))
    out_dir = Path(cfg.out_dir)
    write_config(cfg, out_dir, "train_config.yaml")
    train_cfg = AffordanceTrainConfig(**OmegaConf.to_container(cfg.train, resolve=True))
    summary = train_affordance(cfg.dataset, out_dir, unet_config(cfg), train_cfg, cfg.device, cfg.progress)
    print(f"trained to step {summary['step']} in {summary['seconds']:.1f} s; checkpoint {summary['checkpoint']}")
    return summary


CONF_DIR = str(Path(__file__).resolve().parents[1] / "conf")


@hydra.main(config_path=CONF_DIR, config_name="train_affordance", version_base="1.3")
def main(cfg) -> None:
    run(cfg)


if __name__ == "__main__":
    main()
