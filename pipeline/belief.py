"""Belief stage: V head-camera views of each of N objects -> M particles over its kinematic model (a belief file).

    python -m pipeline.belief                                          # held-out generated object (mixed, seed 100000)
    python -m pipeline.belief object=doors object.seed=100007 detector.views=4 detector.belief.num_particles=200
    python -m pipeline.belief object=drawers num_objects=10            # objects 100000..100009, one file each
    python -m pipeline.belief object=real_val                          # every real validation object, one file each
    python -m pipeline.belief object=real_val object.ids=[40147,46197]  # some of them, in this order
    python -m pipeline.belief object=partnet_mobility object.path=<PartNet-Mobility folder>
    python -m pipeline.belief detector.checkpoint=<step_XXXXXXX.pt or a training run dir>

Object k gives ``out_dir/belief_<k:03d>.npz``: generated object k is seed ``object.seed + k`` (``num_objects``
of them); a real set (``object=real_val``, ``object.root``/``object.ids``, or one ``object.path``) gives one
file per object in set order, each of its real-size copy under ``objects_dir/real`` (``num_objects`` stays
1). A belief file (``perception.belief.belief_file``: particles, candidate links, ``meta.object.folder``: the
object's folder, a real object's real-size copy, with its ``id`` and original ``real_folder``; the views'
camera) is what ``pipeline.plan belief=<file or out_dir>`` plans on; ``belief_<k:03d>.png`` draws the fused
cloud with every particle's joint axes; ``out_dir/belief_config.yaml`` holds the config. The objects are
observed closed, every view drawn around them. Random streams: ``SeedSequence([seed, object.seed + k])``
(also for real object k), spawned into the views, the detector noise and the particles
(``perception.belief.detector_source``), so object k of ``pipeline.belief_coverage`` with the same
``object`` group is this stage's belief of object k.
"""
# No ``from __future__ import annotations``: Hydra/OmegaConf read the schema annotations at runtime.
import dataclasses
import json
import time
from pathlib import Path

import numpy as np
from hydra.core.config_store import ConfigStore

import pipeline  # noqa: F401  (registers ${repo_root:})
from pipeline.files import write_config
from pipeline.objects import (belief_meta, check_observed_objects, detector_source, object_count, object_rng,
                             observed_world)
from pipeline.schemas import BeliefStageSchema
from pipeline.validate import ConfigError
from pipeline.hydra_setup import stage_main

ConfigStore.instance().store(name="belief_schema", node=BeliefStageSchema)


def belief_file_name(k: int) -> str:
    """The file of object k in the stage's folder (name order is object order)."""
    return f"belief_{k:03d}.npz"


def build_one(cfg, source, k: int, out_dir: Path) -> dict:
    """Observe object k, build its belief, save (and draw) it; a summary of what was written."""
    from perception.belief.build import belief_from_observation
    from perception.belief.plot import draw_belief

    object_seed = int(cfg.object.seed) + k
    start = time.perf_counter()
    world, camera = observed_world(cfg, k)
    world_seconds = time.perf_counter() - start
    obs, particle_rng = source.observe(world, camera, object_rng(cfg.seed, object_seed), keep_current=False)
    obs.seconds = {"world": world_seconds, **obs.seconds}
    meta = belief_meta(cfg, source, object_seed, world)
    belief = belief_from_observation(obs, source.config.belief, particle_rng, meta)
    seconds = obs.seconds | {"total": time.perf_counter() - start}
    belief = dataclasses.replace(belief, meta=belief.meta | {"seconds": seconds})
    path = belief.save(out_dir / belief_file_name(k))
    picture = None
    if cfg.draw:
        title = f"{world.desc.name}: {belief.num_particles} particles, {belief.num_links} candidate links"
        picture = draw_belief(belief, path.with_suffix(".png"), obs.frames[0].rgb, title)
    types = np.bincount(belief.joint_type.ravel(), minlength=3)
    print(f"belief of {world.desc.name}: {belief.num_particles} particles x {belief.num_links} candidate links "
          f"over {len(belief.points)} points from {len(obs.frames)} views (detections per view "
          f"{obs.detections_per_view}); joint types prismatic/revolute/fixed {types.tolist()}; "
          f"{seconds['total']:.2f} s ({', '.join(f'{k} {v:.2f}' for k, v in seconds.items() if k != 'total')})")
    print(f"wrote {path}" + (f" and {picture}" if picture else ""))
    return {"belief": str(path), "picture": str(picture) if picture else None, "particles": belief.num_particles,
            "links": belief.num_links, "points": len(belief.points), "seconds": seconds,
            "meta": json.loads(json.dumps(meta))}


def run(cfg) -> dict:
    """Build, save and draw the beliefs of the configured objects; returns a summary (paths, sizes, seconds)."""
    checkpoint, config = check_observed_objects(cfg)
    count = object_count(cfg)
    if cfg.object.source != "generated" and int(cfg.num_objects) != 1:
        raise ConfigError(f"num_objects={cfg.num_objects}: counts generated objects only; object={cfg.object.name} "
                          f"is its {count} real object(s) (choose them with object.ids)")
    out_dir = Path(cfg.out_dir)
    write_config(cfg, out_dir, "belief_config.yaml")
    source = detector_source(cfg, checkpoint, config)
    objects = [build_one(cfg, source, k, out_dir) for k in range(count)]
    return {"out_dir": str(out_dir), "beliefs": [o["belief"] for o in objects], "objects": objects}


main = stage_main("belief", run)


if __name__ == "__main__":
    main()
