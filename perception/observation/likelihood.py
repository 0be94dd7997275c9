"""The observation function of eq. 11: Z(o | s, a) = N(H(o, PCD(f(s, a))); 0, sigma^2), in log space.

With the paper's sigma = 1e-3 m a particle 5 cm off already has likelihood exp(-1250): any product or
normalisation outside log space underflows to 0 and the belief update divides 0 by 0.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.observation.hausdorff import hausdorff_batched, percentile_distances
from perception.observation.scene import PredictedScene

DISTANCES = ("hausdorff", "percentile")


@dataclass(frozen=True)
class ObservationModelConfig:
    """Parameters of the point-cloud observation likelihood."""

    sigma: float = 1e-3
    """Standard deviation of the Gaussian on the distance, metres (the paper's 1e-3)."""
    distance: str = "percentile"
    """``percentile`` (default): the larger directed ``percentile``-th percentile; ``hausdorff``: the paper's
    symmetric max distance (exact, batched). Why the default is robust (measured on 256 px SAPIEN renders of
    generated objects, visibility-aware prediction, observed cloud restricted to points seen before,
    see tests/integration/test_observation_prediction_sapien.py): Hausdorff is 0.294 m for the true
    drawer model and for wrong-joint-type particles alike (0.286 m for all three door particles): a few stray
    points decide it, so at sigma = 1e-3 it carries no information. The 95th percentile: true drawer 3.7 mm
    vs wrong type 122 / 167 mm; true door 3.7 mm vs 99 / 171 mm."""
    percentile: float = 95.0
    """Percentile (0, 100] used when ``distance == "percentile"``; see ``distance`` for why 95."""

    def __post_init__(self) -> None:
        if not self.sigma > 0:
            raise ValueError(f"ObservationModelConfig.sigma={self.sigma} must be > 0 (metres)")
        if self.distance not in DISTANCES:
            raise ValueError(f"ObservationModelConfig.distance={self.distance!r}, expected one of {DISTANCES}")
        if not 0 < self.percentile <= 100:
            raise ValueError(f"ObservationModelConfig.percentile={self.percentile} must be in (0, 100]")


def gaussian_log_density(distance: np.ndarray, sigma: float) -> np.ndarray:
    """log N(distance; 0, sigma^2), elementwise; finite for every finite distance."""
    distance = np.asarray(distance, dtype=np.float64)
    return -0.5 * (distance / sigma) ** 2 - np.log(sigma * np.sqrt(2.0 * np.pi))


def normalized_log_weights(log_weights: np.ndarray) -> np.ndarray:
    """(P,) log weights shifted so that they logsumexp to 0 (prior log weights plus log-likelihoods)."""
    log_weights = np.asarray(log_weights, dtype=np.float64)
    top = log_weights.max()
    if not np.isfinite(top):
        raise ValueError("normalized_log_weights: no particle has a finite log weight (particle depletion)")
    return log_weights - (top + np.log(np.exp(log_weights - top).sum()))


class ObservationModel:
    """log Z(o | s, a) for every particle at once, from a ``PredictedScene`` of post-action predictions."""

    def __init__(self, config: ObservationModelConfig = ObservationModelConfig()):
        self.config = config

    def distances(self, observed: np.ndarray, scene: PredictedScene) -> np.ndarray:
        """(P,) distance (metres) between ``observed`` (N, 3) world points and each particle's prediction."""
        if self.config.distance == "hausdorff":
            return hausdorff_batched(observed, scene)
        return percentile_distances(observed, scene, self.config.percentile)

    def log_likelihood(self, observed: np.ndarray, scene: PredictedScene) -> np.ndarray:
        """(P,) float64 log Z(o | s_p, a)."""
        return gaussian_log_density(self.distances(observed, scene), self.config.sigma)
