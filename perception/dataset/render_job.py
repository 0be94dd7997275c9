"""The render (dataset) job: N objects x C joint configurations x V views, split into shards.

Object i goes to shard ``i % num_shards``. Object i is the generator's object of seed ``object_seed + i``
(so ``object.seed`` alone fixes an object), the real-size copy of real folder ``folders[i]``
(``perception.dataset.object_source``), or the one given ``folder`` as it is. Its joint configurations and
views come from ``SeedSequence(seed).spawn(num_objects)[i]``, so a shard's content does not depend on
which other shards ran, nor in which process.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import sapien

from perception.assets.description import ObjectDescription
from perception.assets.kinematics import joint_axes
from perception.assets.layout import GeneratorConfig
from perception.assets.loader import load_partnet_mobility
from perception.assets.real_size import RealSizeConfig
from perception.config_checks import check_at_least, check_unit_interval
from perception.dataset.annotate import link_index_lut, link_mask, movable_link_annotations
from perception.dataset.coco import coco_document
from perception.dataset.laps import Laps
from perception.dataset.object_source import check_real_set, job_dict, job_folder
from perception.dataset.shards import ShardWriter, write_shard
from perception.world.camera import CameraConfig, HeadCamera
from perception.world.scene import CabinetWorld, Lighting, SceneConfig, random_lighting

LIGHTINGS = ("fixed", "random")
from perception.world.views import front_direction, object_bounds, sample_views


@dataclass(frozen=True)
class RenderJob:
    """Everything that defines a dataset (its hash goes into the manifest)."""

    num_objects: int = 4
    configs: int = 2
    """Random joint configurations per object."""
    views: int = 4
    """Camera views per joint configuration."""
    open_probability: float = 0.7
    """Chance that each joint is drawn open (uniform in its limits) rather than closed."""
    num_shards: int = 2
    seed: int = 0
    object_seed: int = 0
    generator: GeneratorConfig | None = GeneratorConfig()
    """Generated objects; None when ``folder`` or ``folders`` is given."""
    folder: str | None = None
    """A real PartNet-Mobility folder rendered as it is (``num_objects`` 1) instead of generated objects."""
    folders: tuple[str, ...] | None = None
    """A real set: object i is the real-size copy of ``folders[i]`` (``num_objects`` = their count)."""
    real_size: RealSizeConfig = RealSizeConfig()
    """How a real set's copies are sized and weighed (unused without ``folders``)."""
    scene: SceneConfig = SceneConfig()
    camera: CameraConfig = CameraConfig()
    lighting: str = "fixed"
    """fixed: the scene's default lights; random: per-object jittered lights (``scene.random_lighting``)."""

    def __post_init__(self) -> None:
        if self.lighting not in LIGHTINGS:
            raise ValueError(f"lighting {self.lighting!r} is not one of {LIGHTINGS}")
        check_at_least(self, 1, "num_objects", "configs", "views", "num_shards")
        check_at_least(self, 0, "seed", "object_seed")
        check_unit_interval(self, "open_probability")
        check_real_set(self)

    def shard_objects(self, shard: int) -> list[int]:
        return [i for i in range(self.num_objects) if i % self.num_shards == shard]

    def object_folder(self, i: int, objects_dir: Path) -> Path:
        if self.folder is not None:
            return Path(self.folder)
        return job_folder(self, i, objects_dir)

    def as_dict(self) -> dict:
        """The manifest's config (``object_source.job_dict``: a job without a real set as before; fixed
        lighting and default-off furniture options left out, so older datasets keep their config hash)."""
        out = job_dict(self)
        if self.lighting == "fixed":
            out.pop("lighting")
        return out

    def object_lighting(self, stream: np.random.SeedSequence) -> Lighting:
        """Object i's lights: the default, or drawn from a child of its stream (its frames' draws unchanged)."""
        if self.lighting == "fixed":
            return Lighting()
        return random_lighting(np.random.default_rng(stream.spawn(1)[0]))


def _frame_arrays(n: int, h: int, w: int) -> dict[str, np.ndarray]:
    return {"rgb": np.empty((n, h, w, 3), np.uint8), "depth": np.empty((n, h, w), np.float32),
            "mask": np.empty((n, h, w), np.int16), "intrinsics": np.empty((n, 3, 3)),
            "extrinsics": np.empty((n, 4, 4))}


class FramePlan(NamedTuple):
    """What one frame shows: joint values (J,), base pose (4, 4), ``joint_axes`` of them, the qpos record
    (joint name -> value) and the SAPIEN camera pose."""

    q: np.ndarray
    base: np.ndarray
    axes: dict
    qpos: dict[str, float]
    pose: sapien.Pose


def object_plans(world: CabinetWorld, config: CameraConfig, job: RenderJob,
                 rng: np.random.Generator) -> Iterator[FramePlan]:
    """The ``FramePlan`` of each frame of the object in ``world``, in render order. Moves the world's joints
    when a configuration starts, so ask for a frame only once the previous one is downloaded. The draws are
    ``sample_joint_positions`` then ``job.views`` x ``sample_view`` per configuration; the views see the
    closed-state bounds (they do not zoom out when a door opens)."""
    world.set_joint_positions(world.lower)
    bounds = object_bounds(world)
    for _ in range(job.configs):
        q = world.sample_joint_positions(rng, job.open_probability)
        world.set_joint_positions(q)
        base = world.base_pose()
        axes = joint_axes(world.desc, q, base)  # the same for every view of this configuration
        qpos = dict(zip(world.joint_names, map(float, q)))
        for pose in sample_views(config, rng, bounds, front_direction(world), job.views):
            yield FramePlan(q, base, axes, qpos, pose)


def render_object(world: CabinetWorld, camera: HeadCamera, job: RenderJob, rng: np.random.Generator,
                  first_image_id: int, on_frame: Callable[[], None] = lambda: None,
                  out: dict[str, np.ndarray] | None = None, laps: Laps | None = None) -> tuple[dict, list[dict]]:
    """Render ``job.configs x job.views`` frames of the object in ``world``; returns arrays and frame records.

    ``out``, if given, holds the arrays to fill (``job.configs * job.views`` frames each, e.g. views into a
    whole shard's arrays, so the shard needs no concatenation). Frame k + 1 renders while frame k is
    converted and annotated. ``laps``, if given, gets the seconds of each phase."""
    laps = Laps() if laps is None else laps
    desc = world.desc
    lut = link_index_lut(desc, world.segmentation_ids())
    n = job.configs * job.views
    h, w = job.camera.height, job.camera.width
    arrays = _frame_arrays(n, h, w) if out is None else out
    link_names = [link.name for link in desc.links]
    plans = object_plans(world, camera.config, job, rng)
    plan = next(plans, None)
    laps.lap("poses")
    if plan is not None:
        camera.set_pose(plan.pose)
        camera.submit()
        laps.lap("submit")
    records = []
    for k in range(n):
        pictures = camera.download()  # waits for frame k
        laps.lap("render")
        following = next(plans, None)
        laps.lap("poses")
        if following is not None:  # frame k + 1 renders while frame k is converted below
            camera.set_pose(following.pose)
            camera.submit()
            laps.lap("submit")
        frame = pictures.frame(arrays["rgb"][k], arrays["depth"][k])
        mask = link_mask(frame.entity_ids, lut, out=arrays["mask"][k])
        arrays["intrinsics"][k], arrays["extrinsics"][k] = frame.intrinsics, frame.extrinsics
        laps.lap("frame")
        records.append({
            "image_id": first_image_id + k,
            "object": desc.name,
            "object_folder": str(desc.folder),
            "link_names": link_names,
            "qpos": dict(plan.qpos),
            "base_pose": plan.base.tolist(),
            "intrinsics": frame.intrinsics.tolist(),
            "extrinsics": frame.extrinsics.tolist(),
            "links": movable_link_annotations(desc, frame, mask, plan.q, plan.base, axes=plan.axes),
        })
        laps.lap("annotate")
        plan = following
        on_frame()
        laps.lap("progress")
    return arrays, records


def render_shard(job: RenderJob, shard: int, out_dir: Path, on_frame: Callable[[], None] = lambda: None,
                 writer: ShardWriter | None = None, laps: Laps | None = None,
                 objects: Callable[[int], tuple[ObjectDescription, dict]] | None = None) -> Path:
    """Render shard ``shard`` of ``job`` and write it atomically under ``out_dir``; returns its folder.

    With ``writer`` the files are written on its thread while the caller goes on (the folder exists once
    ``writer`` is closed); ``laps``, if given, gets the seconds of each phase; ``objects``, if given, gives
    object i's description and meshes (an ``ObjectPrefetch``), else they are generated and read here."""
    laps = Laps() if laps is None else laps
    streams = np.random.SeedSequence(job.seed).spawn(job.num_objects)
    frames_per_object = job.configs * job.views
    indices = job.shard_objects(shard)
    h, w = job.camera.height, job.camera.width
    if indices:
        arrays = _frame_arrays(len(indices) * frames_per_object, h, w)
    else:  # an empty shard keeps the float64 zero-length arrays it always had
        arrays = {k: np.zeros((0, *v.shape[1:])) for k, v in _frame_arrays(0, h, w).items()}
    records, names = [], []
    for j, i in enumerate(indices):
        laps.restart()
        if objects is None:
            desc, meshes = load_partnet_mobility(job.object_folder(i, Path(out_dir) / "objects")), None
        else:
            desc, meshes = objects(i)
        laps.lap("generate")
        world = CabinetWorld(desc, job.scene, meshes, job.object_lighting(streams[i]))
        camera = HeadCamera(world.scene, job.camera)
        laps.lap("build")
        rows = slice(j * frames_per_object, (j + 1) * frames_per_object)
        _, recs = render_object(world, camera, job, np.random.default_rng(streams[i]), i * frames_per_object,
                                on_frame, out={k: v[rows] for k, v in arrays.items()}, laps=laps)
        records += recs
        names.append(desc.name)
    laps.restart()
    arrays["image_id"] = np.array([r["image_id"] for r in records], dtype=np.int64)
    image_names = [f"shards/shard_{shard:05d}/frames.npz#rgb[{k}]" for k in range(len(records))]
    coco = coco_document(records, arrays["mask"], image_names)
    summary = {"frames": len(records), "objects": names}
    documents = {"annotations": {"frames": records}, "coco": coco, "summary": summary}
    laps.lap("coco")
    if writer is None:
        path = write_shard(out_dir, shard, arrays, documents)
    else:
        path = writer.submit(out_dir, shard, arrays, documents)
    laps.lap("write")
    return path
