"""Evaluate the actionability U-Net on held-out objects: metrics.json (top5_success, random_success, pr_auc)
and heatmap PNGs over the RGB images.

    python -m pipeline.eval_affordance checkpoint=<ckpt> dataset=data/affordance/heldout
    python -m pipeline.eval_affordance checkpoint=<ckpt> object=real_val dataset=data/affordance/real_val

The objects are the dataset's (a ``pipeline.collect_interactions`` output; its views are replayed, real
objects through their real-size copies under ``dataset/objects/real``). ``object`` (optional, the other
stages' group: ``object=real_val``, ``object=partnet_mobility object.root=<folder> object.ids=[...]``, a
generated family) names the objects meant: the dataset must hold exactly them, else ``ConfigError``.
"""
import dataclasses
import json
from pathlib import Path
from typing import Any, Optional

import numpy as np
import torch
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

import pipeline  # noqa: F401  (registers ${dirname:})
from pipeline.files import write_config, write_json_atomic
from pipeline.objects import check_object_group, real_size_config, real_sources
from pipeline.schemas import ObjectSchema, dataclass_with_tuples
from pipeline.validate import ConfigError, check_at_least
from pipeline.hydra_setup import stage_main
from perception.assets.layout import GeneratorConfig, config_dict


@dataclasses.dataclass
class EvalAffordanceSchema:
    paths: Any = MISSING
    checkpoint: str = MISSING
    dataset: str = MISSING
    object: Optional[ObjectSchema] = None
    """The objects ``dataset`` must hold (None: whichever it holds)."""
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

    manifest = read_manifest(cfg.dataset, COLLECT_COMMAND)
    check_dataset_objects(cfg, manifest.get("config", {}))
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
    r = _rate
    pp = " ".join(f"{p}: {r(v['top5_success'])}/{r(v['random_success'])}" for p, v in results["per_primitive"].items())
    mean = results["per_primitive_mean"]
    print(f"top5_success={r(results['top5_success'])} random_success={r(results['random_success'])} "
          f"random_pixel_success={r(results['random_pixel_success'])} (per primitive top5/random {pp}; "
          f"mean {r(mean['top5_success'])}/{r(mean['random_success'])}); pr_auc={r(results['pr_auc'])}; "
          f"label_agreement={r(results['label_agreement'])}; wrote {out_dir / 'metrics.json'}")
    return results


def check_dataset_objects(cfg, job: dict) -> None:
    """``ConfigError`` unless the dataset's job (its manifest config) holds the ``object`` group's objects:
    the same real folders and sizing, or the same generator and ``object.seed``."""
    if cfg.get("object") is None:
        return
    check_object_group(cfg)
    obj = OmegaConf.to_container(cfg.object, resolve=True)
    if obj["source"] == "partnet_mobility":
        want = {"folders": [str(f) for f in real_sources(obj)], "real_size": dataclasses.asdict(real_size_config(obj))}
    else:
        generator = config_dict(dataclass_with_tuples(GeneratorConfig, obj["generator"]))
        want = {"folders": None, "generator": generator, "object_seed": obj["seed"]}
    want, have = json.loads(json.dumps([want, {k: job.get(k) for k in want}]))  # tuples as the manifest's lists
    differ = {k: have[k] for k in want if have[k] != want[k]}
    if differ:
        raise ConfigError(f"object={obj['name']}: dataset={cfg.dataset} holds other objects (its {differ}, the "
                          f"group's {({k: want[k] for k in differ})}); collect the group's with `python -m "
                          "pipeline.collect_interactions object=... out_dir=<dir>` and pass dataset=<dir>")


def _rate(value: float | None) -> str:
    """A metric for the summary line: 3 decimals, or "n/a" where it is undefined (null in metrics.json)."""
    return "n/a" if value is None else f"{value:.3f}"


main = stage_main("eval_affordance", run)


if __name__ == "__main__":
    main()
