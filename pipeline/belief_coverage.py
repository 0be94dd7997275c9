"""Belief coverage: how often the true joint of a task's target link is among the belief's particles.

    python -m pipeline.belief_coverage                                 # 10 held-out mixed objects, seeds 100000..
    python -m pipeline.belief_coverage num_objects=30 object.seed=100100 compare_fractions=[0.0,1.0]
    python -m pipeline.belief_coverage detector.checkpoint=<ckpt or run dir> detector.belief.geometric_fraction=0
    python -m pipeline.belief_coverage object=real_val                 # every real validation object instead
    python -m pipeline.belief_coverage object@real=real_val            # the 10 generated ones and the real ones
    python -m pipeline.belief_coverage object@real=real_val real.ids=[40147,46197]

The ``object`` group is scored into ``coverage.json``'s ``heldout`` section (generated objects) or ``real``
section (a real set, each object through its real-size copy). ``real`` mounts a second, real copy of the group
(``object@real=real_val``; default none) scored into ``real`` beside a generated ``object``; its object k draws
its stream from ``object.seed + k``, as in ``pipeline.belief object=real_val``.

Every target link of every object (a prismatic or revolute joint a task may target: not knobs, buttons,
racks; ``ObjectDescription.target_joints``) is taken as the task's target in turn. A link is covered when a
particle's joint of a candidate link whose segment overlaps the link's observed points (IoU >=
coverage.segment_iou) has its type, an axis within coverage.angle_deg (sign-insensitive) and, if revolute,
passes within coverage.origin_distance of its true origin (``perception.belief.coverage``). The true joints
are read from the object's description at the observed (closed) pose. Each object's detections are sampled
once; the particles are then drawn for ``detector.belief.geometric_fraction`` and for each of
``compare_fractions`` (0: the detector's hypotheses only) from the same stream. Writes ``out_dir/coverage.json``.
The settings are the belief stage's (``pipeline.schemas.BeliefStageSchema``: ``detector.*``, ``camera.*``, ...).
"""
import dataclasses
import time
from pathlib import Path
from typing import Optional

import numpy as np
from hydra.core.config_store import ConfigStore
from omegaconf import OmegaConf

import pipeline  # noqa: F401
from pipeline.files import write_config, write_json_atomic
from pipeline.objects import (check_object_group, check_observed_objects, detector_source, object_count, object_rng,
                             observed_world)
from pipeline.schemas import BeliefStageSchema, ObjectSchema, schema_of
from pipeline.validate import ConfigError
from pipeline.hydra_setup import stage_main
from perception.belief.config import BeliefError
from perception.belief.coverage import CoverageConfig

CoverageSchema = schema_of(CoverageConfig, "CoverageSchema", __name__)


@dataclasses.dataclass
class BeliefCoverageSchema(BeliefStageSchema):
    coverage: CoverageSchema = dataclasses.field(default_factory=CoverageSchema)
    num_objects: int = 10  # generated objects object.seed, object.seed + 1, ... (a real set: its objects)
    compare_fractions: list = dataclasses.field(default_factory=lambda: [0.0, 1.0])
    real: Optional[ObjectSchema] = None  # a real set scored beside a generated object group (object@real=real_val)


ConfigStore.instance().store(name="belief_coverage_schema", node=BeliefCoverageSchema)


def _target_truths(world) -> list:
    """The true joints (``perception.belief.observe.true_joints``) of the links a task may target."""
    from perception.belief.observe import true_joints

    targets = {j.name for kind in ("prismatic", "revolute") for j in world.desc.target_joints(kind)}
    return [t for t in true_joints(world) if t.joint in targets]


def _object_record(cfg, source, index: int, fractions: list[float], coverage: CoverageConfig) -> dict:
    """Object ``index`` of ``cfg.object``: its target links' coverage at each fraction (seed object.seed + index)."""
    from perception.belief.build import belief_from_observation
    from perception.belief.coverage import link_coverage

    object_seed = int(cfg.object.seed) + index
    start = time.perf_counter()
    world, camera = observed_world(cfg, index)
    world_seconds = time.perf_counter() - start
    head = {"object": world.desc.name, "object_seed": object_seed, "folder": str(world.desc.folder)}
    try:
        obs, particle_rng = source.observe(world, camera, object_rng(cfg.seed, object_seed), keep_current=False)
    except BeliefError as err:  # no belief: every link of the object counts as not covered
        miss = {"covered": False, "covered_any_segment": False, "matching_fraction": 0.0, "covered_by": {}}
        return head | {"error": str(err), "links": [
            {"link": t.link, "joint": t.joint, "type": t.type, "observed": None, "segment_found": False,
             "best_iou": 0.0, "by_fraction": {str(f): miss for f in fractions}} for t in _target_truths(world)]}
    truths = _target_truths(world)  # the views left the object closed, as observed
    obs.seconds = {"world": world_seconds, **obs.seconds}
    state = particle_rng.bit_generator.state
    per_fraction = {}
    for f in fractions:
        particle_rng.bit_generator.state = state  # the same particle stream for every fraction
        config = dataclasses.replace(source.config.belief, geometric_fraction=float(f))
        belief = belief_from_observation(obs, config, particle_rng)
        per_fraction[str(f)] = [link_coverage(belief, t, obs.cloud.entity == t.entity, coverage) for t in truths]
    first = per_fraction[str(fractions[0])]  # segment facts do not depend on the fraction
    per_particle = ("covered", "covered_any_segment", "matching_fraction", "covered_by")
    links = [{"link": t.link, "joint": t.joint, "type": t.type, "observed": first[i]["observed"],
              "segment_found": first[i]["segment_found"], "best_iou": first[i]["best_iou"],
              "by_fraction": {f: {key: v[i][key] for key in per_particle} for f, v in per_fraction.items()}}
             for i, t in enumerate(truths)]
    return head | {"candidate_links": obs.links.num_links, "points": obs.cloud.num_points,
                   "detections_per_view": obs.detections_per_view,
                   "seconds": obs.seconds | {"total": time.perf_counter() - start}, "links": links}


def summarize(records: list[dict], fractions: list[float]) -> dict:
    """Coverage per geometric fraction over every target link (errors and unseen links count as misses)."""
    links = [link for r in records for link in r["links"]]
    missing = sum(1 for r in records if "error" in r)
    out = {"objects": len(records), "objects_failed": missing, "links": len(links),
           "links_observed": sum(bool(link["observed"]) for link in links),
           "segment_found": float(np.mean([link["segment_found"] for link in links])) if links else 0.0,
           "mean_seconds": {k: float(np.mean([r["seconds"][k] for r in records if "seconds" in r]))
                            for k in next((r["seconds"] for r in records if "seconds" in r), {})},
           "fractions": {}}
    for f in map(str, fractions):
        row = {"coverage": float(np.mean([link["by_fraction"][f]["covered"] for link in links])) if links else 0.0}
        for kind in ("prismatic", "revolute"):
            sel = [link for link in links if link["type"] == kind]
            row[f"coverage_{kind}"] = float(np.mean([s["by_fraction"][f]["covered"] for s in sel])) if sel else None
            row[f"links_{kind}"] = len(sel)
        row["coverage_any_segment"] = float(np.mean([link["by_fraction"][f]["covered_any_segment"] for link in links])
                                            ) if links else 0.0
        row["matching_particle_fraction"] = float(np.mean([link["by_fraction"][f]["matching_fraction"]
                                                           for link in links])) if links else 0.0
        for source in ("detector", "geometry"):
            row[f"covered_by_{source}"] = float(np.mean([link["by_fraction"][f]["covered_by"].get(source, False)
                                                         for link in links])) if links else 0.0
        out["fractions"][f] = row
    return out


def _fmt(x) -> str:
    return "-" if x is None else f"{x:.2f}"


def _parts(cfg) -> list[tuple[str, object]]:
    """(section, config whose ``object`` is that section's objects): ``object`` as ``heldout`` (generated) or
    ``real``, then a mounted ``real`` set with ``object.seed``'s streams; ``ConfigError`` before any work."""
    own = "heldout" if cfg.object.source == "generated" else "real"
    parts = [(own, cfg)]
    if cfg.real is not None:
        if own == "real":
            raise ConfigError(f"real={cfg.real.name}: object={cfg.object.name} is already a real set (one real set "
                              "a run; real=null)")
        check_object_group(cfg, "real")
        if cfg.real.source != "partnet_mobility":
            raise ConfigError(f"real.source={cfg.real.source}: real takes a real set (object@real=real_val)")
        real = OmegaConf.to_container(cfg.real, resolve=True) | {"seed": int(cfg.object.seed)}
        parts.append(("real", OmegaConf.merge(cfg, {"object": real})))
    return parts


def run(cfg) -> dict:
    """Observe every object, sample its particles at each fraction, score them; write ``coverage.json``."""
    checkpoint, config = check_observed_objects(cfg)
    coverage = CoverageConfig(**OmegaConf.to_container(cfg.coverage, resolve=True))
    fraction = float(cfg.detector.belief.geometric_fraction)
    fractions = [fraction] + [float(f) for f in cfg.compare_fractions if float(f) != fraction]
    for f in fractions:
        dataclasses.replace(config.belief, geometric_fraction=f)  # each compared fraction must be in [0, 1]
    parts = _parts(cfg)
    out_dir = Path(cfg.out_dir)
    write_config(cfg, out_dir, "belief_coverage_config.yaml")
    source = detector_source(cfg, checkpoint, config)
    start = time.perf_counter()
    result = {"checkpoint": str(source.checkpoint), "coverage_config": dataclasses.asdict(coverage),
              "fractions": fractions}
    for name, part in parts:
        records, count = [], object_count(part)
        for i in range(count):
            records.append(_object_record(part, source, i, fractions, coverage))
            r = records[-1]
            links = r.get("error") or " ".join(
                f"{link['link']}({link['type'][0]}):{int(link['by_fraction'][str(fractions[0])]['covered'])}"
                for link in r["links"])
            print(f"{name} object {i + 1}/{count} {r['object']} seed {r['object_seed']}: {links}", flush=True)
        result[name] = {"object": part.object.name, "summary": summarize(records, fractions), "objects": records}
    result["seconds"] = time.perf_counter() - start
    write_json_atomic(out_dir / "coverage.json", result, indent=1)
    for name, _ in parts:
        s = result[name]["summary"]
        print(f"{name} ({result[name]['object']}): {s['objects']} objects ({s['objects_failed']} failed), "
              f"{s['links']} target links, segment found {s['segment_found']:.2f}; mean seconds per object "
              + ", ".join(f"{k} {v:.2f}" for k, v in s["mean_seconds"].items()))
        for f, row in s["fractions"].items():
            kinds = ", ".join(f"{kind} {_fmt(row[f'coverage_{kind}'])} of {row[f'links_{kind}']}"
                              for kind in ("prismatic", "revolute"))
            print(f"  geometric_fraction={f}: coverage {row['coverage']:.2f} ({kinds}); by detector hypotheses "
                  f"{row['covered_by_detector']:.2f}, by geometric ones {row['covered_by_geometry']:.2f}")
    print(f"wrote {out_dir / 'coverage.json'} ({result['seconds']:.1f} s)")
    return result


main = stage_main("belief_coverage", run)


if __name__ == "__main__":
    main()
