"""The detector belief: a trained part detector turns V head-camera views of an object into a KinematicBelief.

One object loads the detector once and builds beliefs for any number of worlds; the belief stage, the
coverage study and the plan stage's ``belief=detector`` all go through it. Random streams: the ``rng`` of a
build is spawned into three, for the views, the detector noise and the particles, so a build is the same
whatever was drawn before it.
"""
from __future__ import annotations

import time
import weakref
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from perception.belief.config import BeliefConfig, BeliefError
from perception.belief.particles import KinematicBelief
from perception.config_checks import check_at_least
from perception.detector.config import NoiseConfig
from perception.detector.refine import RefineConfig
from perception.world.camera import CameraConfig, HeadCamera
from perception.world.scene import CabinetWorld


@dataclass(frozen=True)
class DetectorBeliefConfig:
    """How the detector belief is built (the belief and plan stages' ``detector.*``, without the checkpoint)."""

    views: int = 3
    """V head-camera views of the closed object."""
    belief: BeliefConfig = field(default_factory=BeliefConfig)
    """Cloud fusion, association across views and particle sampling."""
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    """The detector's noise model (input noise, class and joint perturbations)."""
    refine: RefineConfig = field(default_factory=RefineConfig)
    """Depth refinement of the predicted axes and origins."""

    def __post_init__(self) -> None:
        check_at_least(self, 1, "views")


class DetectorBelief:
    """A loaded detector checkpoint that builds ``KinematicBelief`` s: ``belief = source(world, camera, rng)``.

    checkpoint: a detector ``step_XXXXXXX.pt``; device: where the detector runs ("cpu", "cuda").
    """

    def __init__(self, checkpoint: Path, config: DetectorBeliefConfig = DetectorBeliefConfig(), device: str = "cpu"):
        from perception.detector.checkpoint import detector_from, load_checkpoint, training_camera

        self.checkpoint, self.config, self.device = Path(checkpoint), config, device
        ckpt = load_checkpoint(self.checkpoint, device=device)
        self.model = detector_from(ckpt, self.checkpoint, device)
        self.step = int(ckpt["step"])
        self.trained_camera: dict | None = training_camera(ckpt)
        """The camera the detector was trained through (None for old checkpoints)."""
        self._extra = weakref.WeakKeyDictionary()  # world -> its camera of the training camera's config

    def check_camera(self, camera: CameraConfig) -> None:
        """``BeliefError`` unless ``camera`` takes the detector's image size and training field of view."""
        size = self.model.config.image_size
        if (camera.width, camera.height) != (size, size):
            raise BeliefError(f"camera.width/height={camera.width}x{camera.height} but the detector {self.checkpoint} "
                              f"expects {size}x{size} images; set camera.width={size} camera.height={size}")
        trained = self.trained_camera
        if trained is not None and abs(float(trained["fovy_deg"]) - camera.fovy_deg) > 1e-6:
            raise BeliefError(f"camera.fovy_deg={camera.fovy_deg} but the detector {self.checkpoint} was trained on "
                              f"{trained['fovy_deg']} degree views; use camera=detector or camera.fovy_deg="
                              f"{trained['fovy_deg']}")

    def viewing_camera(self, world: CabinetWorld, camera: HeadCamera) -> HeadCamera:
        """``camera`` where it is the detector's training camera (or that is unknown); otherwise a second camera
        of the training camera's config, placed at ``camera``'s pose (made once per world)."""
        trained = self.trained_camera
        if trained is None or all(trained[k] == getattr(camera.config, k) for k in ("fovy_deg", "width", "height")):
            return camera
        if world not in self._extra:
            fields = {k: tuple(v) if isinstance(v, list) else v for k, v in trained.items()}
            self._extra[world] = HeadCamera(world.scene, CameraConfig(**fields), name="belief")
        self._extra[world].set_pose(camera.camera.entity.get_pose())
        return self._extra[world]

    def observe(self, world: CabinetWorld, camera: HeadCamera, rng: np.random.Generator, keep_current: bool):
        """(``Observation``: the fused cloud and candidate links of ``config.views`` views, the particle stream).

        keep_current: view 0 is ``camera``'s pose, where it is left (the robot's head); otherwise every view
        is drawn. ``BeliefError`` where no candidate link is found. ``Observation.seconds`` gains ``views``.
        """
        from perception.belief.build import detect_links
        from perception.belief.observe import capture_views
        from perception.detector.predict import Predictor

        view_rng, noise_rng, particle_rng = rng.spawn(3)
        start = time.perf_counter()
        frames = capture_views(world, camera, int(self.config.views), view_rng, keep_current=keep_current)
        seconds = time.perf_counter() - start
        predictor = Predictor(self.model, frames[0].intrinsics, self.config.noise, self.device, self.config.refine)
        obs = detect_links(frames, predictor, self.config.belief, noise_rng)
        obs.seconds = {"views": seconds, **obs.seconds}
        return obs, particle_rng

    def build(self, world: CabinetWorld, camera: HeadCamera, rng: np.random.Generator, keep_current: bool = True,
              meta: dict | None = None) -> KinematicBelief:
        """The belief of ``world``'s object seen through ``camera`` (see ``observe``), with ``meta``."""
        from perception.belief.build import belief_from_observation

        obs, particle_rng = self.observe(world, camera, rng, keep_current)
        return belief_from_observation(obs, self.config.belief, particle_rng, meta)

    def __call__(self, world: CabinetWorld, camera: HeadCamera, rng: np.random.Generator) -> KinematicBelief:
        """The plan stage's belief builder: view 0 is the execution camera's pose (through ``viewing_camera``),
        which the execution camera keeps."""
        meta = {"source": "detector", "object": {"name": world.desc.name, "folder": str(world.desc.folder)},
                "checkpoint": str(self.checkpoint)}
        return self.build(world, self.viewing_camera(world, camera), rng, keep_current=True, meta=meta)
