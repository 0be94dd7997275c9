"""The main job: [render -> train detector] -> held-out detector check -> collect interactions -> train
affordance -> beliefs (generated and real held-out objects) -> plan.

    python -m pipeline.run                         # the embedded default: the shipped detector, minutes on 2 CPU cores
    python -m pipeline.run experiment=from_scratch # the same, but the detector rendered for and trained in the run
    python -m pipeline.run experiment=run_full     # the README's full sizes on a GPU (conf/experiment/run_full.yaml)
    python -m pipeline.run task=open_door planner=pomcpow
    python -m pipeline.run objects=real_val               # the belief stage on the real validation objects

``detector`` names a detector checkpoint to use as it is (by default the one the repository ships,
``checkpoints/detector_r18_small.pt``, made by the commands in its ``.json`` card); ``detector=null`` renders a
training set and trains one in the run (``render``, ``train_detector``). Either way ``render_heldout`` renders
objects no detector trained on and ``eval_detector`` scores the detector on them and on the real objects of
its ``object@real`` overrides. Every stage is the stage's own command (``pipeline.render``,
``pipeline.train_detector``, ...) composed with the overrides under ``stages.<name>`` plus the links to the
stages before it (``stage_overrides``). A stage's output folder is ``data/pipeline/<stage>_<hash>`` with the
hash of its resolved config (upstream folders included, and the shipped checkpoint's sha256, so a change
upstream rebuilds everything after it); a folder holding ``stage_complete.json`` is reused as it is, and an
interrupted stage resumes inside its folder (shards, checkpoints, episodes are all resumable). The belief
stage observes ``objects`` (an object group: the task's generated family by default, or real objects such
as ``real_val``), ``belief_real`` (when ``stages.belief_real`` is a list) the real objects it names, and the
plan stage plans on both folders' files (episode e on the e-th, cycling, of the belief files whose object
has a link the task may target). Ends with ``report.html`` (pipeline/report.py: every stage's time and
output, the detector's metrics and pictures, the belief pictures, each episode's actions, outcome and strip)
and ``summary.json`` (per stage: seconds or reused; the detector's metrics; the plan's success, return,
steps; ``report``: the page's path), and prints both.
"""
# No ``from __future__ import annotations``: Hydra reads the schema annotations at runtime.
import dataclasses
import hashlib
import json
import logging
import time
from pathlib import Path
from typing import Any, Optional

from hydra import compose
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf

import pipeline  # noqa: F401  (registers ${repo_root:})
from pipeline.files import config_hash, write_json_atomic
from pipeline.hydra_setup import stage_main
from pipeline.validate import ConfigError
from planning.solvers.registry import SOLVERS
from robot.tasks import get_task

log = logging.getLogger(__name__)
MARKER = "stage_complete.json"


@dataclasses.dataclass
class RunSchema:
    paths: Any = MISSING
    task: str = MISSING  # set by the task group (conf/task/, default open_drawer)
    planner: str = "strug"  # the plan stage's solver (a name in conf/solver/)
    detector: Optional[str] = None  # a detector checkpoint used as it is; None: render and train one in the run
    objects: Optional[str] = None  # the belief stage's object group (conf/object/); None: the task's family
    device: str = "cpu"
    out_dir: str = MISSING
    stages: Any = dataclasses.field(default_factory=dict)
    """Per stage (``STAGES``): a list of that stage's command-line overrides; ``belief_real: null`` skips it."""


ConfigStore.instance().store(name="run_schema", node=RunSchema)


def stage_hash(cfg: DictConfig) -> str:
    """Hash of a composed stage config without its output folder and display flags."""
    c = OmegaConf.to_container(cfg, resolve=True)
    for key in ("out_dir", "progress", "hydra"):
        c.pop(key, None)
    return config_hash(c, length=12)


def run_stage(name: str, config_name: str, overrides: list[str], root: Path, fn, salt: str = "") -> tuple[Path, dict]:
    """Compose stage ``name``, reuse its folder if complete, else run ``fn(cfg)`` there and mark it done;
    ``salt`` joins the config in the folder's hash (what the config names by path only, e.g. a file's sha256)."""
    cfg = compose(config_name=config_name, overrides=overrides + ["out_dir=/unset"])
    out = root / f"{name}_{stage_hash(cfg) if not salt else config_hash([stage_hash(cfg), salt], length=12)}"
    marker = out / MARKER
    if marker.is_file():
        log.info("%s: reusing %s", name, out)
        return out, {**json.loads(marker.read_text()), "reused": True}
    cfg = compose(config_name=config_name, overrides=overrides + [f"out_dir={out}"])
    log.info("%s: running in %s", name, out)
    start = time.perf_counter()
    result = fn(cfg)
    record = {"seconds": time.perf_counter() - start, "out_dir": str(out), "reused": False,
              "result": json.loads(json.dumps(result, default=str))}
    write_json_atomic(marker, record)
    return out, record


STAGES = ("render", "train_detector", "render_heldout", "eval_detector", "collect_interactions", "train_affordance",
          "belief", "belief_real", "plan")
"""In run order; each stage's config is conf/<name>.yaml (``CONFIGS`` where it is another stage's)."""
CONFIGS = {"render_heldout": "render", "belief_real": "belief"}


def active_stages(cfg: DictConfig) -> tuple[str, ...]:
    """The stages this run runs: no detector training with a given ``detector``, no ``belief_real`` without
    its overrides."""
    skip = {"render", "train_detector"} if cfg.detector else set()
    if cfg.stages.get("belief_real") is None:
        skip.add("belief_real")
    return tuple(name for name in STAGES if name not in skip)


def detector_checkpoint(cfg: DictConfig, up: dict[str, Path]) -> str:
    """The detector every later stage uses: the given ``detector``, else the run's trained one."""
    return str(cfg.detector) if cfg.detector else str(up["train_detector"])


def stage_overrides(cfg: DictConfig, name: str, up: dict[str, Path]) -> list[str]:
    """Stage ``name``'s overrides: ``stages.<name>`` plus the links to ``up``, the folders of the stages before it."""
    own = [str(v) for v in OmegaConf.to_container(cfg.stages, resolve=True).get(name, [])]
    device = [f"device={cfg.device}"]
    root = Path(cfg.out_dir)
    if name == "train_detector":
        return own + device + [f"dataset={up['render']}"]
    if name == "train_affordance":
        return own + device + [f"dataset={up['collect_interactions']}"]
    if name == "eval_detector":
        return own + device + [f"checkpoint={detector_checkpoint(cfg, up)}", f"dataset={up['render_heldout']}",
                               f"real_dir={root / 'eval_real'}", f"objects_dir={root / 'belief_objects'}"]
    if name == "belief":  # a real set: all of it
        objects = [f"object={cfg.objects}", "num_objects=1"] if cfg.objects else [f"object={get_task(cfg.task).family}"]
        return own + device + [f"detector.checkpoint={detector_checkpoint(cfg, up)}", *objects,
                               f"objects_dir={root / 'belief_objects'}"]
    if name == "belief_real":
        return own + device + [f"detector.checkpoint={detector_checkpoint(cfg, up)}", f"objects_dir={root / 'belief_objects'}"]
    if name == "plan":
        beliefs = ",".join(str(up[b]) for b in ("belief", "belief_real") if b in up)
        return own + [f"task={cfg.task}", f"solver={cfg.planner}", f"belief=[{beliefs}]",
                      f"affordance_checkpoint={up['train_affordance']}", f"device={cfg.device}",
                      f"objects_dir={root / 'objects'}"]
    return own


def metric_line(m: dict) -> str:
    return " ".join(f"{k} {m[k]:.3f}" for k in ("PDet", "MA"))


def run(cfg: DictConfig) -> dict:
    from pipeline import belief, collect_interactions, eval_detector, plan, render, train_affordance, train_detector
    from pipeline.report import write_report

    if cfg.planner not in SOLVERS:
        raise ConfigError(f"planner={cfg.planner}: unknown solver; valid solvers: {', '.join(sorted(SOLVERS))}")
    get_task(cfg.task)  # an unknown task fails before any work
    root = Path(cfg.out_dir)
    salt = ""
    if cfg.detector:
        shipped = Path(str(cfg.detector))
        if not shipped.is_file():
            raise ConfigError(f"detector={cfg.detector}: no such checkpoint file (detector=null, or "
                              "experiment=from_scratch, trains one in the run)")
        salt = hashlib.sha256(shipped.read_bytes()).hexdigest()
    fns = {"render": render.run, "train_detector": train_detector.run, "render_heldout": render.run,
           "eval_detector": eval_detector.run, "collect_interactions": collect_interactions.run,
           "train_affordance": train_affordance.run, "belief": belief.run, "belief_real": belief.run, "plan": plan.run}
    summary: dict[str, Any] = {"task": cfg.task, "planner": cfg.planner, "stages": {},
                               "detector": {"checkpoint": str(cfg.detector), "sha256": salt} if salt else {"trained": True}}
    up: dict[str, Path] = {}
    for name in active_stages(cfg):
        after_detector = name not in ("render", "train_detector", "render_heldout", "collect_interactions",
                                      "train_affordance")
        up[name], summary["stages"][name] = run_stage(name, CONFIGS.get(name, name), stage_overrides(cfg, name, up),
                                                      root, fns[name], salt if after_detector else "")
    metrics = json.loads((up["eval_detector"] / "metrics.json").read_text())
    summary["detector"]["metrics"] = {k: metrics[k] for k in ("heldout", "real") if k in metrics}
    planned = up["plan"]
    results = json.loads((planned / "results.json").read_text())
    summary["plan"] = {k: results[k] for k in ("mean", "stderr", "success_rate", "drag_rate", "mean_steps",
                                                "mean_decision_seconds", "perception_misses", "episodes")}
    beliefs = [up[b] for b in ("belief", "belief_real") if b in up]
    summary["pictures"] = sorted(str(p) for p in list(planned.glob("episode_*.png")) + [q for b in beliefs for q in b.glob("*.png")]
                                 + [str(q) for q in metrics.get("pictures", [])])
    summary["report"] = str(root / "report.html")
    summary = json.loads(json.dumps(summary, default=str))
    write_report(summary, Path(summary["report"]))
    write_json_atomic(root / "summary.json", summary)
    lines = [f"{n:22s} " + ("reused" if r["reused"] else "%.1f s" % r["seconds"]) for n, r in summary["stages"].items()]
    print("\n".join(["pipeline.run summary (" + str(root) + ")"] + lines))
    det = summary["detector"]["metrics"]
    print("detector: " + ("shipped " + str(cfg.detector) if cfg.detector else "trained in the run") + "; held-out "
          + metric_line(det["heldout"]) + ("; real " + metric_line(det["real"]["pooled"]) if "real" in det else ""))
    print(f"plan: {cfg.planner} on {cfg.task}: return {results['mean']:.2f} +- {results['stderr']:.2f}, success "
          f"{results['success_rate']:.2f}, steps {results['mean_steps']:.1f}, decision {results['mean_decision_seconds']:.2f} s")
    print("pictures: " + ", ".join(summary["pictures"]))
    print(f"report: {summary['report']}")
    return summary


main = stage_main("run", run)


if __name__ == "__main__":
    main()
