"""Evaluate the actionability U-Net on held-out objects: metrics.json (top5_success, random_success, pr_auc)
and heatmap PNGs over the RGB images.

    python -m pipeline.eval_affordance checkpoint=<ckpt> dataset=data/affordance/heldout
"""
import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import torch
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

import pipeline  # noqa: F401  (registers ${dirname:})
from pipeline.files import write_config, write_json_atomic
from pipeline.validate import check_at_least
from pipeline.hydra_setup import stage_main


@dataclasses.dataclass
class EvalAffordanceSchema:
    paths: Any = MISSING
    checkpoint: str = MISSING
    dataset: str = MISSING
    out_dir: str = MISSING
    top_k: int = 5
    heatmap_frames: int = 4
    seed: int = 0
    check_labels: int = 8
    """Stored interactions per view re-executed to check that execution reproduces the labels."""
    device: str = "cpu"
    num_threads: int = 1
    progress: bool = True


ConfigStore.instance().store(name="eval_affordance_schema", node=EvalAffordanceSchema)


def run(cfg) -> dict:
    from perception.affordance.evaluate import evaluate_affordance
    from perception.affordance.train import COLLECT_COMMAND, load_affordance
    from perception.detector.dataset import read_manifest

    read_manifest(cfg.dataset, COLLECT_COMMAND)
    for key, minimum in (("top_k", 1), ("heatmap_frames", 0), ("check_labels", 0), ("num_threads", 1)):
        check_at_least(cfg[key], key, minimum)
    torch.set_num_threads(int(cfg.num_threads))
    model = load_affordance(cfg.checkpoint, device=cfg.device)
    out_dir = Path(cfg.out_dir)
    write_config(cfg, out_dir, "eval_config.yaml")
    rng = np.random.default_rng(np.random.SeedSequence(cfg.seed))
    results = evaluate_affordance(model, cfg.dataset, out_dir, rng, cfg.top_k, cfg.heatmap_frames, cfg.progress,
                                  cfg.check_labels)
    results |= {"checkpoint": str(cfg.checkpoint), "dataset": str(cfg.dataset)}
    write_json_atomic(out_dir / "metrics.json", results, indent=1)
    pp = " ".join(f"{p}: {v['top5_success']:.3f}/{v['random_success']:.3f}"
                  for p, v in results["per_primitive"].items())
    print(f"top5_success={results['top5_success']:.3f} random_success={results['random_success']:.3f} "
          f"random_pixel_success={results['random_pixel_success']:.3f} (per primitive top5/random {pp}; "
          f"mean {results['per_primitive_mean']['top5_success']:.3f}/"
          f"{results['per_primitive_mean']['random_success']:.3f}); pr_auc={results['pr_auc']:.3f}; "
          f"label_agreement={results['label_agreement']:.3f}; wrote {out_dir / 'metrics.json'}")
    return results


main = stage_main("eval_affordance", run)


if __name__ == "__main__":
    main()
