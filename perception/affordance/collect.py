"""Sharded, resumable collection of pull interactions on generated or real objects (Where2Act-style data).

Object i of a job is the generator's object ``object_seed + i``, or the real-size copy of real folder
``folders[i]`` (``perception.dataset.object_source``), and goes to shard ``i % num_shards``; its
joint configurations, views and sampled pixels come from ``SeedSequence(seed).spawn(num_objects)[i]``,
so a shard's content does not depend on which other shards ran. Each frame stores the RGB-D view, the
link mask, the movable-pixel mask and ``pixels`` sampled interactions per primitive on movable links
(a pull on a fixed link or the background is a failure by the label's first rule, so it needs no
simulation; the trainer uses those pixels as free negatives).
"""
from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from perception.affordance.interactions import PRIMITIVES, PullConfig, execute_pull, pull_direction, surface_normals
from perception.assets.layout import GeneratorConfig
from perception.assets.loader import load_partnet_mobility
from perception.assets.real_size import RealSizeConfig
from perception.config_checks import check_at_least, check_unit_interval
from perception.dataset.annotate import link_index_lut, link_mask
from perception.dataset.object_source import check_real_set, job_dict, job_folder, real_fields_from_dict
from perception.dataset.shards import write_shard
from perception.world.camera import CameraConfig, HeadCamera
from perception.world.scene import CabinetWorld, SceneConfig
from perception.world.views import object_bounds, sample_view


@dataclass(frozen=True)
class InteractionJob:
    """Everything that defines an interaction dataset (its hash goes into the manifest)."""

    num_objects: int = 120
    configs: int = 3
    """Joint configurations (one view each) per object."""
    pixels: int = 24
    """Sampled movable-link pixels per frame; each is pulled with every primitive."""
    open_probability: float = 0.5
    num_shards: int = 4
    seed: int = 0
    object_seed: int = 0
    generator: GeneratorConfig | None = GeneratorConfig()
    """Generated objects; None with ``folders``."""
    folders: tuple[str, ...] | None = None
    """A real set: object i is the real-size copy of ``folders[i]`` (``num_objects`` = their count)."""
    real_size: RealSizeConfig = RealSizeConfig()
    """How a real set's copies are sized and weighed (unused without ``folders``)."""
    scene: SceneConfig = SceneConfig()
    camera: CameraConfig = CameraConfig()
    pull: PullConfig = PullConfig()

    def __post_init__(self) -> None:
        check_at_least(self, 1, "num_objects", "configs", "pixels", "num_shards")
        check_at_least(self, 0, "seed", "object_seed")
        check_unit_interval(self, "open_probability")
        check_real_set(self)

    def shard_objects(self, shard: int) -> list[int]:
        return [i for i in range(self.num_objects) if i % self.num_shards == shard]

    def object_folder(self, i: int, objects_dir: Path) -> Path:
        """Object ``i``'s folder under ``objects_dir`` (generated, or a real-size copy)."""
        return job_folder(self, i, objects_dir)

    def as_dict(self) -> dict:
        """The manifest's config (``object_source.job_dict``: a job without a real set as before)."""
        return job_dict(self)


@dataclass
class SceneView:
    """One view of one object configuration, ready for pulls. Images are (H, W)."""

    world: CabinetWorld
    rgb: np.ndarray
    depth: np.ndarray
    mask: np.ndarray
    """int16 link index, -1 background."""
    movable: np.ndarray
    """bool: pixel on a movable link."""
    points: np.ndarray
    """(H, W, 3) world points, metres (0 where depth is 0)."""
    normals: np.ndarray
    """(H, W, 3) outward unit world normals."""

    def pull(self, row: int, col: int, primitive: str, config: PullConfig):
        """Execute ``primitive`` at pixel (row, col); returns a ``PullResult``."""
        from perception.affordance.interactions import PullResult

        li = int(self.mask[row, col])
        if li < 0:
            return PullResult(False, False, 0.0, 0.0, 0.0)
        direction = pull_direction(primitive, self.normals[row, col])
        return execute_pull(self.world, self.world.desc.links[li].name, self.points[row, col], direction, config)


def scene_views(job: InteractionJob, i: int, objects_dir: Path, rng: np.random.Generator) -> Iterator[SceneView]:
    """The ``job.configs`` views of object ``i`` (world state set for each while it is yielded)."""
    desc = load_partnet_mobility(job.object_folder(i, objects_dir))
    world = CabinetWorld(desc, job.scene)
    camera = HeadCamera(world.scene, job.camera)
    lut = link_index_lut(desc, world.segmentation_ids())
    movable_links = np.array([any(j.child == link.name for j in desc.movable_joints) for link in desc.links])
    world.set_joint_positions(world.lower)
    bounds = object_bounds(world)
    for _ in range(job.configs):
        world.set_joint_positions(world.sample_joint_positions(rng, job.open_probability))
        camera.set_pose(sample_view(world, camera.config, rng, bounds))
        frame = camera.capture()
        mask = link_mask(frame.entity_ids, lut)
        h, w = mask.shape
        points = np.zeros((h, w, 3), np.float32)
        pts, pix = frame.points_world()
        points[pix[:, 0], pix[:, 1]] = pts
        eye = np.linalg.inv(frame.extrinsics)[:3, 3]
        normals = surface_normals(points, frame.depth > 0, eye)
        movable = (mask >= 0) & movable_links[np.clip(mask, 0, None)]
        yield SceneView(world, frame.rgb, frame.depth, mask, movable, points, normals)


def collect_shard(job: InteractionJob, shard: int, out_dir: Path, on_interaction: Callable[[], None] = lambda: None) -> Path:
    """Collect and atomically write shard ``shard`` of ``job`` under ``out_dir``; returns its folder."""
    streams = np.random.SeedSequence(job.seed).spawn(job.num_objects)
    h, w = job.camera.height, job.camera.width
    images = {"rgb": [], "depth": [], "mask": [], "movable": []}
    rows = []  # (frame, row, col, primitive, success, movable, joint_change, cosine)
    frames = []
    for i in job.shard_objects(shard):
        view_stream, pick_stream = streams[i].spawn(2)  # views replayable without the pixel draws (eval)
        rng = np.random.default_rng(pick_stream)
        for view in scene_views(job, i, Path(out_dir) / "objects", np.random.default_rng(view_stream)):
            f = len(frames)
            for k, v in (("rgb", view.rgb), ("depth", view.depth), ("mask", view.mask), ("movable", view.movable)):
                images[k].append(v)
            frames.append({"object": view.world.desc.name, "object_index": i})
            candidates = np.argwhere(view.movable)
            if len(candidates) == 0:
                continue
            picks = candidates[rng.choice(len(candidates), size=min(job.pixels, len(candidates)), replace=False)]
            for r, c in picks:
                for p, primitive in enumerate(PRIMITIVES):
                    res = view.pull(int(r), int(c), primitive, job.pull)
                    rows.append((f, r, c, p, res.success, res.movable, res.joint_change, res.cosine))
                    on_interaction()
    table = np.array(rows, dtype=np.float64).reshape(-1, 8)
    arrays = {k: np.stack(v) if v else np.zeros((0, h, w) + ((3,) if k == "rgb" else ()))
              for k, v in images.items()}
    arrays |= {"frame": table[:, 0].astype(np.int64), "pixel": table[:, 1:3].astype(np.int64),
               "primitive": table[:, 3].astype(np.int64), "success": table[:, 4].astype(bool),
               "joint_change": table[:, 6], "cosine": table[:, 7]}
    summary = {"frames": len(frames), "interactions": len(rows), "successes": int(table[:, 4].sum()),
               "objects": sorted({fr["object"] for fr in frames})}
    return write_shard(out_dir, shard, arrays, {"frames": {"frames": frames}, "summary": summary})


def view_rng(job: InteractionJob, i: int) -> np.random.Generator:
    """The generator ``scene_views`` of object ``i`` used in ``collect_shard`` (to replay its views)."""
    return np.random.default_rng(np.random.SeedSequence(job.seed).spawn(job.num_objects)[i].spawn(2)[0])


def job_from_dict(d: dict) -> InteractionJob:
    """``InteractionJob`` from ``as_dict()`` output (a manifest's ``config``)."""
    t = lambda cls, v: cls(**{k: tuple(x) if isinstance(x, list) else x for k, x in v.items()})  # noqa: E731
    generator = None if d.get("generator") is None else t(GeneratorConfig, d["generator"])
    return InteractionJob(**(d | {"generator": generator, "scene": t(SceneConfig, d["scene"]),
                                  "camera": t(CameraConfig, d["camera"]), "pull": t(PullConfig, d["pull"])}
                             | real_fields_from_dict(d)))


def interactions_of(job: InteractionJob) -> int:
    """Upper bound of the interactions a job runs (frames x pixels x primitives)."""
    return job.num_objects * job.configs * job.pixels * len(PRIMITIVES)
