"""The main job: assets -> render -> train detector -> collect interactions -> train affordance -> belief -> plan.

    python -m pipeline.run                         # the embedded small default (minutes on 2 CPU cores)
    python -m pipeline.run task=open_door planner=pomcpow
    python -m pipeline.run object=real_val                # belief and plan on the real validation objects

Every stage is the stage's own command (``pipeline.render``, ``pipeline.train_detector``, ...) composed with
the overrides under ``stages.<name>`` plus the links to the stages before it. A stage's output folder is
``data/pipeline/<stage>_<hash>`` with the hash of its resolved config (upstream folders included, so a
change upstream rebuilds everything after it); a folder holding ``stage_complete.json`` is reused as it is,
and an interrupted stage resumes inside its folder (shards, checkpoints, episodes are all resumable).
The belief stage observes ``object`` (an object group: the task's generated family by default, or real
objects such as ``real_val``), and the plan stage plans on its output folder (``belief=<folder>``: episode
e on the e-th, cycling, of the belief files whose object has a link the task may target).
Ends with ``summary.json`` (per stage: seconds or reused; the plan's success, return, steps) and prints it.
"""
# No ``from __future__ import annotations``: Hydra reads the schema annotations at runtime.
import dataclasses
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
    object: Optional[str] = None  # the belief stage's object group (conf/object/); None: the task's family
    device: str = "cpu"
    out_dir: str = MISSING
    stages: Any = dataclasses.field(default_factory=dict)
    """Per stage (render, train_detector, collect_interactions, train_affordance, belief, plan): a list of
    that stage's command-line overrides."""


ConfigStore.instance().store(name="run_schema", node=RunSchema)


def stage_hash(cfg: DictConfig) -> str:
    """Hash of a composed stage config without its output folder and display flags."""
    c = OmegaConf.to_container(cfg, resolve=True)
    for key in ("out_dir", "progress", "hydra"):
        c.pop(key, None)
    return config_hash(c, length=12)


def run_stage(name: str, config_name: str, overrides: list[str], root: Path, fn) -> tuple[Path, dict]:
    """Compose stage ``name``, reuse its folder if complete, else run ``fn(cfg)`` there and mark it done."""
    cfg = compose(config_name=config_name, overrides=overrides + ["out_dir=/unset"])
    out = root / f"{name}_{stage_hash(cfg)}"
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


def run(cfg: DictConfig) -> dict:
    from pipeline import belief, collect_interactions, plan, render, train_affordance, train_detector

    if cfg.planner not in SOLVERS:
        raise ConfigError(f"planner={cfg.planner}: unknown solver; valid solvers: {', '.join(sorted(SOLVERS))}")
    root = Path(cfg.out_dir)
    s = {k: list(v) for k, v in OmegaConf.to_container(cfg.stages, resolve=True).items()}
    family = get_task(cfg.task).family
    summary: dict[str, Any] = {"task": cfg.task, "planner": cfg.planner, "stages": {}}
    device = [f"device={cfg.device}"]
    data, rec = run_stage("render", "render", s.get("render", []), root, render.run)
    summary["stages"]["render"] = rec
    ckpt, rec = run_stage("train_detector", "train_detector", s.get("train_detector", []) + device + [f"dataset={data}"],
                          root, train_detector.run)
    summary["stages"]["train_detector"] = rec
    inter, rec = run_stage("collect_interactions", "collect_interactions", s.get("collect_interactions", []), root,
                           collect_interactions.run)
    summary["stages"]["collect_interactions"] = rec
    aff, rec = run_stage("train_affordance", "train_affordance",
                         s.get("train_affordance", []) + device + [f"dataset={inter}"], root, train_affordance.run)
    summary["stages"]["train_affordance"] = rec
    objects = [f"object={cfg.object}", "num_objects=1"] if cfg.object else [f"object={family}"]  # a real set: all of it
    bel, rec = run_stage("belief", "belief", s.get("belief", []) + device + [
        f"detector.checkpoint={ckpt}", *objects, f"objects_dir={root / 'belief_objects'}"], root, belief.run)
    summary["stages"]["belief"] = rec
    planned, rec = run_stage("plan", "plan", s.get("plan", []) + [
        f"task={cfg.task}", f"solver={cfg.planner}", f"belief={bel}",
        f"affordance_checkpoint={aff}", f"device={cfg.device}",
        f"objects_dir={root / 'objects'}"], root, plan.run)
    summary["stages"]["plan"] = rec
    results = json.loads((planned / "results.json").read_text())
    summary["plan"] = {k: results[k] for k in ("mean", "stderr", "success_rate", "drag_rate", "mean_steps",
                                                "mean_decision_seconds", "perception_misses", "episodes")}
    summary["pictures"] = sorted(str(p) for p in list(planned.glob("episode_*.png")) + list(bel.glob("*.png")))
    write_json_atomic(root / "summary.json", json.loads(json.dumps(summary, default=str)))
    lines = [f"{n:22s} " + ("reused" if r["reused"] else "%.1f s" % r["seconds"]) for n, r in summary["stages"].items()]
    print("\n".join(["pipeline.run summary (" + str(root) + ")"] + lines))
    print(f"plan: {cfg.planner} on {cfg.task}: return {results['mean']:.2f} +- {results['stderr']:.2f}, success "
          f"{results['success_rate']:.2f}, steps {results['mean_steps']:.1f}, decision {results['mean_decision_seconds']:.2f} s")
    print("pictures: " + ", ".join(summary["pictures"]))
    return summary


main = stage_main("run", run)


if __name__ == "__main__":
    main()
