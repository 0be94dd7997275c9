"""The belief stage's pipeline in library form: views -> fused cloud -> noisy detections -> candidate links
-> particles. ``detect_links`` stops before the particles, so several particle configs can share one set
of detections (the coverage study compares them that way).
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
import torch

from perception.belief.association import CandidateLinks, associate, lift_detections
from perception.belief.cloud import ObservedCloud, fuse_views
from perception.belief.config import BeliefConfig, BeliefError
from perception.belief.handles import split_by_handles
from perception.belief.particles import KinematicBelief
from perception.belief.sampling import sample_particles
from perception.detector.predict import Predictor
from perception.world.camera import Frame

log = logging.getLogger(__name__)


@dataclass
class Observation:
    """The views, their fused cloud and the candidate links found in them (plus timings, seconds)."""

    frames: list[Frame]
    cloud: ObservedCloud
    links: CandidateLinks
    detections_per_view: list[int]
    seconds: dict = field(default_factory=dict)

    @property
    def intrinsics(self) -> np.ndarray:
        return np.stack([f.intrinsics for f in self.frames])

    @property
    def extrinsics(self) -> np.ndarray:
        return np.stack([f.extrinsics for f in self.frames])

    @property
    def image_size(self) -> tuple[int, int]:
        return tuple(self.frames[0].depth.shape)


def detector_images(frames: list[Frame], predictor: Predictor) -> torch.Tensor:
    """(V, C, S, S) float detector input of ``frames``: RGB in [0, 1], then depth * depth_scale for C = 4."""
    cfg = predictor.model.config
    rgb = torch.from_numpy(np.stack([f.rgb for f in frames])).permute(0, 3, 1, 2).float() / 255.0
    if cfg.in_channels == 4:
        depth = torch.from_numpy(np.stack([f.depth for f in frames]))[:, None].float() * cfg.depth_scale
        rgb = torch.cat([rgb, depth], dim=1)
    h, w = frames[0].depth.shape
    if (h, w) != (cfg.image_size, cfg.image_size):
        raise BeliefError(f"views are {w}x{h} px but the detector expects {cfg.image_size}x{cfg.image_size} "
                          f"(model.image_size); set camera.width={cfg.image_size} camera.height={cfg.image_size}")
    return rgb


def detect_links(frames: list[Frame], predictor: Predictor, config: BeliefConfig,
                 rng: np.random.Generator) -> Observation:
    """Fuse ``frames``, sample ``config.n_samples`` noisy detector passes per view, associate them.

    A view without any detection (in every sample) is a stated fallback: it still adds its points to the
    cloud, a warning is logged, and the other views' detections make the links. No detection in any view is
    a ``BeliefError`` (no links are made up from geometry alone).
    """
    if not frames:
        raise BeliefError("detect_links: no views")
    seconds = {}
    start = time.perf_counter()
    cloud = fuse_views(np.stack([f.depth for f in frames]), np.stack([f.intrinsics for f in frames]),
                       np.stack([f.extrinsics for f in frames]), config, np.stack([f.entity_ids for f in frames]))
    seconds["cloud"] = time.perf_counter() - start
    start = time.perf_counter()
    samples = predictor.predict(detector_images(frames, predictor), config.n_samples, rng,
                                np.stack([f.depth for f in frames]))
    seconds["detector"] = time.perf_counter() - start
    start = time.perf_counter()
    per_view = [sum(len(s["scores"]) for s in view) for view in samples]
    empty = [v for v, n in enumerate(per_view) if n == 0]
    if len(empty) == len(frames):
        raise BeliefError(f"no detection in any of the {len(frames)} views ({config.n_samples} samples each, "
                          f"noise.score_threshold={predictor.noise.score_threshold}): the detector sees no "
                          "movable part (check the checkpoint, or lower noise.score_threshold)")
    if empty:
        log.warning("views %s have no detection in any of %d samples; their points stay in the cloud and the "
                    "other views' detections make the candidate links", empty, config.n_samples)
    lifted = lift_detections(cloud, samples, np.stack([f.extrinsics for f in frames]), config)
    links = split_by_handles(cloud, associate(cloud, lifted, config, raw_count=sum(per_view)), config)
    seconds["association"] = time.perf_counter() - start
    return Observation(frames, cloud, links, per_view, seconds)


def belief_from_observation(obs: Observation, config: BeliefConfig, rng: np.random.Generator,
                            meta: dict | None = None) -> KinematicBelief:
    """Sample the particles of ``obs`` (``sampling.sample_particles``); ``meta`` gains the views' stats."""
    start = time.perf_counter()
    meta = dict(meta or {})
    meta.update({"views": len(obs.frames), "detections_per_view": obs.detections_per_view,
                 "views_without_detections": [v for v, n in enumerate(obs.detections_per_view) if n == 0],
                 "association": obs.links.stats, "support_heights": list(obs.cloud.support_heights)})
    belief = sample_particles(obs.cloud, obs.links, config, rng, obs.intrinsics, obs.extrinsics, obs.image_size, meta)
    obs.seconds["particles"] = time.perf_counter() - start
    return belief


def build_belief(frames: list[Frame], predictor: Predictor, config: BeliefConfig, rng: np.random.Generator,
                 meta: dict | None = None) -> tuple[KinematicBelief, Observation]:
    """The whole stage on ``frames``: a ``KinematicBelief`` and the ``Observation`` it came from."""
    obs = detect_links(frames, predictor, config, rng)
    return belief_from_observation(obs, config, rng, meta), obs
