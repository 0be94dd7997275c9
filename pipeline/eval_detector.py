"""Evaluate a detector checkpoint: OPD metrics (PDet, M, MA, MAO) written to ``metrics.json``.

    python -m pipeline.eval_detector checkpoint=<ckpt> dataset=data/render/det_heldout   # + the real_val objects
    python -m pipeline.eval_detector checkpoint=<ckpt> dataset=<dir> real=null           # skip the real objects
    python -m pipeline.eval_detector checkpoint=<ckpt> real.ids=[40147,46197]            # some real_val objects
    python -m pipeline.eval_detector checkpoint=<ckpt> object@real=partnet_mobility real.path=<folder>
    python -m pipeline.eval_detector checkpoint=<ckpt> 'dataset=[<dir>,<dir>,...]'  # several splits, pooled

``dataset`` should hold objects whose seeds were not used in training (render it with another
``object.seed``); a list of datasets is scored split by split (``heldout_splits``) and pooled (``heldout``:
one mAP over all their frames). ``real`` is a real set of the ``object`` group (``object@real=<option>``;
default the validation split ``real_val``, where the project reports real numbers): each object's real-size
copy (under ``objects_dir/real``, on the floor) is rendered by the world at the model's image size (cached
and resumable under ``real_dir``), evaluated one by one (``real.<id>``) and pooled. Axes and origins are
refined on each frame's depth (``refine.*``, ``RefineConfig``; ``refine.enabled=false`` turns it off);
``*_head_only`` entries score the motion head's own outputs.
"""
import dataclasses
from pathlib import Path
from typing import Any, Optional

import numpy as np
import torch
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

import pipeline  # noqa: F401
from pipeline.files import resolve_checkpoint, write_config, write_json_atomic
from pipeline.objects import check_object_group, real_folders, real_sources
from pipeline.schemas import (ModelSchema, ObjectSchema, RefineSchema, dataclass_with_tuples, model_config,
                              refine_config)
from pipeline.validate import ConfigError, check_at_least
from pipeline.hydra_setup import stage_main


@dataclasses.dataclass
class EvalDetectorSchema:
    paths: Any = MISSING
    model: Optional[ModelSchema] = None
    refine: RefineSchema = dataclasses.field(default_factory=RefineSchema)
    checkpoint: str = MISSING
    dataset: Any = MISSING  # a render-stage directory, or a list of them (pooled)
    out_dir: str = MISSING
    real: Optional[ObjectSchema] = None  # a real set (object@real=real_val; real=null: none)
    objects_dir: str = MISSING  # where the real-size copies are written
    real_dir: str = MISSING  # the rendered real objects (cache)
    real_configs: int = 4
    real_views: int = 4
    real_seed: int = 2
    sheet_frames: int = 2  # frames per object (real) and per split (held-out) drawn in predictions_*.png; 0: none
    min_pixels: int = 16
    device: str = "cpu"
    num_threads: int = 1
    progress: bool = True


ConfigStore.instance().store(name="eval_detector_schema", node=EvalDetectorSchema)


def render_real(asset: Path, out_dir: Path, image_size: int, configs: int, views: int, seed: int,
                camera: dict | None = None, density: float = 100.0) -> Path:
    """Render one real folder (a real-size copy) through the render job (skipped when its shard is complete).

    camera: the ``CameraConfig`` fields of the detector's training data (its field of view is kept; the
    size is ``image_size``); None: the default head camera. density: of a folder without a stated mass."""
    from perception.dataset.render_job import RenderJob, render_shard
    from perception.dataset.shards import is_complete, update_manifest
    from perception.world.camera import CameraConfig
    from perception.world.scene import SceneConfig

    if not (asset / "mobility.urdf").is_file():
        raise FileNotFoundError(f"real object {asset}: no mobility.urdf (set STRUG_ASSETS, or real=null)")
    job = RenderJob(num_objects=1, configs=configs, views=views, num_shards=1, seed=seed, generator=None,
                    folder=str(asset.resolve()), scene=SceneConfig(density=density),
                    camera=dataclass_with_tuples(CameraConfig, (camera or {}) | {"width": image_size, "height": image_size}))
    update_manifest(out_dir, job.as_dict(), 1)
    if not is_complete(out_dir, 0):
        render_shard(job, 0, out_dir)
    update_manifest(out_dir, job.as_dict(), 1)
    return out_dir


def sheet_frames(data, gts: list[dict], preds: list[dict], n: int, name: str) -> list[tuple]:
    """Up to ``n`` frames of ``data``, spread over it, as ``prediction_sheet`` draws them."""
    picks = np.linspace(0, len(data) - 1, n).round().astype(int) if n and len(data) else []
    return [(data.image(i)[:3].permute(1, 2, 0).numpy(), np.asarray(data.frames[i]["intrinsics"]), gts[i], preds[i],
             f"{name} #{i}") for i in dict.fromkeys(int(i) for i in picks)]


def run(cfg) -> dict:
    """Evaluate on ``dataset`` and on each real object of ``real``; write ``out_dir/metrics.json``."""
    from perception.detector.checkpoint import detector_from, load_checkpoint, training_camera
    from perception.detector.dataset import ShardDataset, read_manifest
    from perception.detector.evaluate import collect, collect_splits, head_only, pooled
    from perception.detector.metrics import opd_metrics
    from perception.detector.prediction_sheet import prediction_sheet

    splits = list(cfg.dataset) if OmegaConf.is_list(cfg.dataset) else [cfg.dataset]
    if not splits:
        raise ConfigError("dataset=[]: give a held-out render-stage directory (or a list of them)")
    for path in splits:
        read_manifest(path)
    if cfg.real is not None:
        try:
            check_object_group(cfg, "real")
        except ConfigError as err:
            raise ConfigError(f"{err}; real=null skips the real objects") from None
        if cfg.real.source != "partnet_mobility":
            raise ConfigError(f"real.source={cfg.real.source}: real takes a real set (object@real=real_val)")
    for key in ("real_configs", "real_views", "num_threads"):
        check_at_least(cfg[key], key, 1)
    check_at_least(cfg.min_pixels, "min_pixels", 0)
    check_at_least(cfg.sheet_frames, "sheet_frames", 0)
    torch.set_num_threads(int(cfg.num_threads))
    expected = model_config(cfg.model) if cfg.model is not None else None
    checkpoint = resolve_checkpoint(cfg.checkpoint, "detector", "checkpoint")
    ckpt = load_checkpoint(checkpoint, expected, cfg.device)
    model = detector_from(ckpt, checkpoint, cfg.device)
    step, camera = ckpt["step"], training_camera(ckpt)
    mc = model.config
    out_dir = Path(cfg.out_dir)
    write_config(cfg, out_dir, "eval_config.yaml")

    def dataset(path) -> ShardDataset:
        return ShardDataset(path, mc.image_size, mc.in_channels, mc.depth_scale, cfg.min_pixels)

    refine = refine_config(cfg.refine)
    dataset_field = OmegaConf.to_container(cfg.dataset) if OmegaConf.is_list(cfg.dataset) else str(cfg.dataset)
    results = {"checkpoint": str(checkpoint), "step": step, "model": mc.as_dict(), "dataset": dataset_field,
               "refine": dataclasses.asdict(refine)}
    collected = collect_splits(model, (dataset(path) for path in splits), cfg.device, cfg.progress, refine)
    sheet: dict[str, list] = {"heldout": [], "real": []}
    for path, (gts, preds) in zip(splits, collected):
        sheet["heldout"] += sheet_frames(dataset(path), gts, preds, cfg.sheet_frames, Path(path).name)
    per_split = {str(path): opd_metrics(*c) for path, c in zip(splits, collected)}
    gts, preds = pooled(collected)
    results["heldout"] = opd_metrics(gts, preds)
    results["heldout_head_only"] = opd_metrics(gts, head_only(preds))
    if len(splits) > 1:
        results["heldout_splits"] = per_split
    pooled_gt, pooled_pred, real = [], [], {}
    sources = real_sources(cfg.real, "real") if cfg.real is not None else []
    copies = real_folders(cfg.real, cfg.objects_dir, "real") if sources else []
    if sources:
        results["real_set"] = {"object": cfg.real.name, "ids": [f.name for f in sources],
                               "folders": [str(f) for f in copies]}
    for original, copy in zip(sources, copies):
        fov = f"_fov{camera['fovy_deg']:g}" if camera else ""
        folder = render_real(copy, Path(cfg.real_dir) / f"{copy.name}_{mc.image_size}px{fov}", mc.image_size,
                             cfg.real_configs, cfg.real_views, cfg.real_seed, camera, float(cfg.real.density))
        gts, preds = collect(model, dataset(folder), cfg.device, progress=cfg.progress, refine=refine)
        real[original.name] = opd_metrics(gts, preds)
        sheet["real"] += sheet_frames(dataset(folder), gts, preds, cfg.sheet_frames, original.name)
        pooled_gt += gts
        pooled_pred += preds
    if real:
        results["real"] = {"pooled": opd_metrics(pooled_gt, pooled_pred),
                           "pooled_head_only": opd_metrics(pooled_gt, head_only(pooled_pred)), **real}
    results["pictures"] = [str(prediction_sheet(frames, out_dir / f"predictions_{name}.png"))
                           for name, frames in sheet.items() if frames]
    write_json_atomic(out_dir / "metrics.json", results, indent=1)
    line = lambda m: " ".join(f"{k}={m[k]:.3f}" for k in ("PDet", "M", "MA", "MAO"))  # noqa: E731
    for path, m in results.get("heldout_splits", {}).items():
        print(f"held-out split {path}: {line(m)}")
    print(f"held-out {', '.join(map(str, splits))}: {line(results['heldout'])} "
          f"(motion head alone: {line(results['heldout_head_only'])})")
    if real:
        print(f"real {cfg.real.name} ({len(real)} objects, pooled): {line(results['real']['pooled'])}")
    print(f"wrote {out_dir / 'metrics.json'}" + "".join(f", {p}" for p in results["pictures"]))
    return results


main = stage_main("eval_detector", run)


if __name__ == "__main__":
    main()
