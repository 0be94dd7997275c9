"""Plan stage: judged manipulation episodes (Table I's robotics columns) for one solver on one task.

    python -m pipeline.plan task=open_drawer solver=strug episodes=10
    python -m pipeline.plan -m task=shelf,open_drawer,open_door solver=random,pomcp,pomcpow,strug
    python -m pipeline.plan belief=detector detector.checkpoint=<ckpt>   # the trained detector's belief
    python -m pipeline.plan belief=<belief file or the belief stage's folder>   # beliefs built beforehand
    python -m pipeline.plan task=open_door object=real_val episodes=20          # real objects (real-world size)
    python -m pipeline.plan object=partnet_mobility object.root=<folder> object.ids=[45213]

Each episode builds a held-out object of the task's family (or takes a real object of the ``object``
group: episode e plans on the e-th, cycling, of the group's objects that have a link the task may target),
views it, builds the belief, plans with the solver on the belief's particles (kinematic backend), executes
each action in SAPIEN physics on the true object and updates the belief on the camera's cloud. ``belief``
is ``oracle`` (truth plus structured errors), ``detector`` (``detector.*``: the belief stage's settings,
views from the execution camera) or a belief file of ``pipeline.belief``: every episode then runs on the
file's object with its particles, the execution camera at its view 0; a folder of belief files gives episode
e its e-th file (name order, cycling) among those whose object has a link the task may target.
Writes ``episodes.jsonl`` (resumable: finished episodes of the same config are kept), ``results.json`` (the
evaluate stage's keys, so ``pipeline.table`` reads it) and ``config.yaml``.
"""
# No ``from __future__ import annotations``: the schemas are pickled into joblib workers.
import dataclasses
import logging
import math
import sys
from pathlib import Path
from typing import Any, Optional

import numpy as np
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf
from tqdm import tqdm

import pipeline  # noqa: F401  (registers ${repo_root:})
from pipeline.builders import check_budget
from pipeline.config_schema import register_configs
from pipeline.files import config_fingerprint, json_line, prepare_run_dir, resolve_checkpoint, write_json_atomic
from pipeline.hydra_setup import stage_main
from pipeline.objects import real_folders, real_size_config, real_sources
from pipeline.schemas import (CameraSchema, DetectorBeliefSchema, ObjectSchema, dataclass_with_tuples,
                              detector_belief_config, schema_of)
from pipeline.validate import ConfigError, check_at_least
from perception.assets.loader import load_partnet_mobility
from perception.belief.motion import MotionFitConfig
from perception.belief.oracle import OracleConfig
from perception.observation.likelihood import ObservationModelConfig
from perception.world.camera import CameraConfig
from robot.config import ManipulationConfig
from robot.episode import LOSS_REASONS, loss_reason, run_judged_episode
from robot.experiment import EpisodeSetupConfig, PerceptionMiss, has_task_target, setup_episode, shows_task_target
from robot.tasks import get_task
from planning.solvers.registry import make_solver, solver_config

log = logging.getLogger(__name__)
OracleSchema = schema_of(OracleConfig, "OracleSchema", __name__)
DomainSchema = schema_of(ManipulationConfig, "DomainSchema", __name__)
ObservationSchema = schema_of(ObservationModelConfig, "ObservationSchema", __name__)
MotionFitSchema = schema_of(MotionFitConfig, "MotionFitSchema", __name__)
_SETUP = EpisodeSetupConfig()


@dataclasses.dataclass
class PlanSchema:
    paths: Any = MISSING
    solver: Any = MISSING
    task: str = MISSING  # set by the task group (conf/task/, default open_drawer)
    episodes: int = 10
    seed: int = 0
    object_seed: int = _SETUP.object_seed
    object: Optional[ObjectSchema] = None  # real objects (object=real_val, object=partnet_mobility object.root=..)
    belief: Any = _SETUP.belief  # oracle | detector | a belief file of pipeline.belief, a folder of them, or a list of files and folders
    affordance_checkpoint: Optional[str] = None  # a U-Net run dir or step file: biases the pulls' grasps
    device: str = "cpu"
    draw_episodes: int = 1  # episode_<e>.png (renders before/after each action, belief) for the first episodes
    detector: DetectorBeliefSchema = dataclasses.field(default_factory=DetectorBeliefSchema)  # belief=detector
    num_particles: int = OracleConfig.num_particles  # belief=oracle or detector (over detector.belief.num_particles)
    camera: CameraSchema = dataclasses.field(default_factory=CameraSchema)
    oracle: OracleSchema = dataclasses.field(default_factory=OracleSchema)
    domain: DomainSchema = dataclasses.field(default_factory=DomainSchema)
    search: Any = dataclasses.field(default_factory=dict)
    observation: ObservationSchema = dataclasses.field(default_factory=ObservationSchema)  # eq. 11 on the cloud
    motion_fit: MotionFitSchema = dataclasses.field(default_factory=MotionFitSchema)  # hypotheses from a pull's motion
    objects_dir: str = MISSING
    out_dir: str = MISSING
    resume: bool = True
    progress: bool = True


register_configs()
ConfigStore.instance().store(name="plan_schema", node=PlanSchema)


def _setup_config(c: dict) -> EpisodeSetupConfig:
    oracle = dataclass_with_tuples(OracleConfig, {**c["oracle"], "num_particles": c["num_particles"]})
    source = c["belief"] if c["belief"] in ("oracle", "detector") else "detector"  # a file: a detector belief
    return EpisodeSetupConfig(c["object_seed"], source, dataclass_with_tuples(CameraConfig, c["camera"]), oracle)


def _grasp_scorer(c: dict):
    if not c.get("affordance_checkpoint"):
        return None
    from perception.affordance.train import load_affordance
    from robot.affordance_scores import point_scores

    checkpoint = resolve_checkpoint(c["affordance_checkpoint"], "affordance", "affordance_checkpoint")
    model = load_affordance(checkpoint, device=c["device"])
    return lambda frame, belief: point_scores(model, frame, belief)


def _belief_source(c: dict):
    """What gives the episodes their beliefs: None (the oracle), a ``DetectorBelief`` or the belief files
    (a list of those whose object has a link the task may target)."""
    if c["belief"] == "oracle":
        return None
    if c["belief"] == "detector":  # the detector path needs torch and a checkpoint
        from perception.belief.detector_source import DetectorBelief

        checkpoint = resolve_checkpoint(c["detector"]["checkpoint"], "detector", "detector.checkpoint")
        return DetectorBelief(checkpoint, detector_belief_config(c["detector"], c["num_particles"]), c["device"])
    return _target_belief_files(c)


def _target_belief_files(c: dict) -> list[Path]:
    from perception.belief.belief_file import belief_files, load_belief_file

    task = get_task(c["task"])
    files = [f for f in belief_files(c["belief"])
             if has_task_target(task, load_partnet_mobility(load_belief_file(f).object_folder))]
    if not files:
        raise ConfigError(f"belief={c['belief']}: no belief file's object has a link task={c['task']} may target")
    return files


def episode_objects(c: dict) -> list[Path] | None:
    """The real-size copies episodes cycle over (the ``object`` group's objects with a link the task may
    target that shows when closed: ``shows_task_target``), or None: generated objects of the task's family."""
    if not c.get("object"):
        return None
    task = get_task(c["task"])
    folders = [f for f in real_folders(c["object"], c["objects_dir"])
               if shows_task_target(task, load_partnet_mobility(f))]
    if not folders:
        raise ConfigError(f"object={c['object']['name']}: none of its objects has a link task={c['task']} may target "
                          f"({task.target_joint} joints that are not knobs, buttons or racks)")
    return folders


def _check_belief(c: dict) -> None:
    """``belief``: oracle, detector (with ``detector.*`` and an existing checkpoint) or belief files enough
    for every episode; ``ConfigError`` / ``FileNotFoundError`` name the field."""
    if c["belief"] == "detector":
        detector_belief_config(c["detector"], c["num_particles"])
        if not c["detector"]["checkpoint"]:
            raise ConfigError("belief=detector needs detector.checkpoint=<step_XXXXXXX.pt or a training run dir>")
        resolve_checkpoint(c["detector"]["checkpoint"], "detector", "detector.checkpoint")
    elif c["belief"] != "oracle":
        if c.get("object"):
            raise ConfigError(f"object={c['object']['name']} with belief={c['belief']}: a belief file names its own "
                              "object; drop one of them")
        _target_belief_files(c)


def _check_object(c: dict) -> None:
    """``object``: absent (generated objects of the task's family) or a real object group."""
    if not c.get("object"):
        return
    if c["object"]["source"] != "partnet_mobility":
        raise ConfigError(f"object={c['object']['name']}: the plan stage's generated objects are the task's family "
                          "(object_seed); object= takes real objects (object=real_val, object=partnet_mobility ...)")
    real_sources(c["object"])
    real_size_config(c["object"])


def validate(c: dict) -> None:
    """Check every setting of the resolved config ``c`` before any work: counts, the solver with ``search.*``,
    the task's domain, the belief source, the checkpoints; the error names the field."""
    check_at_least(c["episodes"], "episodes", 1)
    for key in ("seed", "object_seed", "draw_episodes"):
        check_at_least(c[key], key, 0)
    try:
        name, settings = solver_settings(c)
        solver_config(name, **settings)
    except (ValueError, TypeError) as err:
        raise ConfigError(f"solver={c['solver']['name']}: {err}") from err
    check_budget(name, settings)
    dataclass_with_tuples(ManipulationConfig, {**c["domain"], "task": c["task"]})
    dataclass_with_tuples(ObservationModelConfig, c["observation"])
    fit = dataclass_with_tuples(MotionFitConfig, c["motion_fit"])
    if fit.particles > 0 and c["domain"].get("backend") == "physics":
        raise ConfigError("motion_fit.particles > 0 replaces hypotheses during an episode, which the physics "
                          "backend's articulations cannot follow: add motion_fit.particles=0 to domain.backend=physics")
    _setup_config(c)
    _check_object(c)
    _check_belief(c)
    if c["affordance_checkpoint"]:
        resolve_checkpoint(c["affordance_checkpoint"], "affordance", "affordance_checkpoint")


def _episode_belief(source, episode: int, objects: list[Path] | None = None):
    """(belief builder, object folder) of ``episode``: with belief files, the file's belief and object, the
    execution camera put at the file's view 0; otherwise ``source`` and the episode's real object (None: the
    generated one)."""
    if not isinstance(source, list):
        return source, None if objects is None else objects[episode % len(objects)]
    from perception.belief.belief_file import load_belief_file
    from robot.judge import camera_pose

    loaded = load_belief_file(source[episode % len(source)])

    def builder(world, camera, rng):
        camera.set_pose(camera_pose(loaded.belief.extrinsics[0]))
        return loaded.belief

    return builder, loaded.object_folder


def solver_settings(c: dict) -> tuple[str, dict]:
    """(name, settings): the solver's node with ``search.*`` applied to the fields its
    config has (one search setup for every solver of a study; the budget stays ``solver.num_sims``)."""
    solver = dict(c["solver"])
    name = solver.pop("name")
    fields = {f.name for f in dataclasses.fields(solver_config(name))}
    solver.update({k: v for k, v in c["search"].items() if k in fields})
    return name, solver


def run_one(c: dict, episode: int, source, scorer=None, out: Path | None = None,
            objects: list[Path] | None = None) -> dict[str, Any]:
    """Episode ``episode`` as a JSON-ready record; ``source``: what ``_belief_source`` gives; ``objects``:
    what ``episode_objects`` gives."""
    setup_rng = np.random.default_rng(np.random.SeedSequence([c["seed"], episode, 0]))
    agent_rng = np.random.default_rng(np.random.SeedSequence([c["seed"], episode, 1]))
    domain_cfg = dataclass_with_tuples(ManipulationConfig, {**c["domain"], "task": c["task"]})
    builder, folder = _episode_belief(source, episode, objects)
    try:
        ep = setup_episode(c["task"], episode, _setup_config(c), domain_cfg, Path(c["objects_dir"]), setup_rng, builder,
                           scorer, folder)
    except PerceptionMiss as err:
        log.warning("episode %d: %s (recorded as a perception miss, return 0)", episode, err)
        return {"episode": episode, "perception_miss": True, "object": None if folder is None else
                load_partnet_mobility(folder).name, "discounted_return": 0.0, "undiscounted_return": 0.0,
                "steps": 0, "success": False, "dragged": False, "simulations": 0, "planning_seconds": 0.0,
                "depletions": 0, "error": str(err), "loss": "perception_miss"}
    name, settings = solver_settings(c)
    planner = make_solver(name, ep.domain, **settings)
    draw = out is not None and episode < c["draw_episodes"]
    result = run_judged_episode(ep.domain, planner, ep.judge, agent_rng, keep_frames=draw,
                                closest_particle=ep.closest_particle,
                                observation=dataclass_with_tuples(ObservationModelConfig, c["observation"]),
                                motion_fit=dataclass_with_tuples(MotionFitConfig, c["motion_fit"]))
    if draw:
        from pipeline.episode_plot import draw_episode

        draw_episode(result, ep.belief, out / f"episode_{episode}.png",
                     f"{name} on {c['task']}: {ep.world.desc.name}, target {ep.target_link_name}")
    target_open = ep.judge.target_open()
    target = ep.domain.config.target_link if ep.target_link_name is not None else None
    return {"episode": episode, "perception_miss": False, "object": ep.world.desc.name, "target": ep.target_link_name,
            "target_open": target_open,
            "loss": loss_reason(result.actions, result.success, result.dragged, target, target_open),
            "discounted_return": result.discounted_return, "undiscounted_return": result.undiscounted_return,
            "steps": result.steps, "success": result.success, "dragged": result.dragged,
            "actions": [[str(v) if isinstance(v, str) else round(float(v), 4) for v in a] for a in result.actions],
            "base_displacements": result.base_displacements, "true_particle_weight": result.true_particle_weight,
            "decision_seconds": result.planning_seconds, "update_seconds": result.update_seconds,
            "planning_seconds": float(sum(result.planning_seconds)), "simulations": 0, "depletions": result.depletions,
            "refits": result.refits,
            "num_particles": ep.belief.num_particles, "num_links": ep.belief.num_links}


def summarize(records: list[dict]) -> dict[str, Any]:
    returns = np.array([r["discounted_return"] for r in records])
    decisions = [s for r in records for s in r.get("decision_seconds", [])]
    n = len(returns)
    return {"mean": float(returns.mean()), "stderr": float(returns.std(ddof=1) / math.sqrt(n)) if n > 1 else 0.0,
            "returns": returns.tolist(), "success_rate": float(np.mean([r["success"] for r in records])),
            "drag_rate": float(np.mean([r["dragged"] for r in records])),
            "perception_misses": int(sum(r["perception_miss"] for r in records)),
            "losses": {k: sum(r.get("loss") == k for r in records) for k in LOSS_REASONS},
            "objects": sorted({r["object"] for r in records if r.get("object")}),
            "mean_steps": float(np.mean([r["steps"] for r in records])),
            "mean_decision_seconds": float(np.mean(decisions)) if decisions else 0.0,
            "max_decision_seconds": float(np.max(decisions)) if decisions else 0.0}


def run(cfg: DictConfig) -> dict[str, Any]:
    """Run (or finish) ``cfg.episodes`` judged episodes and write the results under ``cfg.out_dir``."""
    c = OmegaConf.to_container(cfg, resolve=True)
    validate(c)
    fingerprint = config_fingerprint(c, exclude=("out_dir", "objects_dir", "draw_episodes"))
    out = Path(c["out_dir"])
    finished = prepare_run_dir(out, cfg, fingerprint, c["resume"])
    source, scorer, objects = _belief_source(c), _grasp_scorer(c), episode_objects(c)
    label = f"{c['solver']['name']} on {c['task']}"
    with open(out / "episodes.jsonl", "a") as logf, tqdm(total=c["episodes"], initial=len(finished), desc=label,
                                                         unit="ep", disable=not c["progress"], file=sys.stderr) as bar:
        for e in range(c["episodes"]):
            if e in finished:
                continue
            finished[e] = run_one(c, e, source, scorer, out, objects)
            logf.write(json_line({**finished[e], "fingerprint": fingerprint}))
            logf.flush()
            bar.update(1)
            bar.set_postfix(mean=f"{np.mean([finished[i]['discounted_return'] for i in finished]):.2f}")
    records = [finished[i] for i in range(c["episodes"])]
    results = {"domain": c["task"], "solver": c["solver"]["name"], "episodes": c["episodes"], "seed": c["seed"],
               "num_sims": c["solver"].get("num_sims"), "belief": c["belief"], **summarize(records),
               "fingerprint": fingerprint, "config": c}
    write_json_atomic(out / "results.json", results)
    log.info("%s: mean %.2f +- %.2f, success %.2f, drag %.2f, decision %.2f s", label, results["mean"],
             results["stderr"], results["success_rate"], results["drag_rate"], results["mean_decision_seconds"])
    return results


main = stage_main("plan", run)


if __name__ == "__main__":
    main()
