"""The observation function of eq. 11: Z(o | s, a) = N(H(o, PCD(f(s, a))); 0, sigma^2), in log space.

With the paper's sigma = 1e-3 m a particle 5 cm off already has likelihood exp(-1250): any product or
normalisation outside log space underflows to 0 and the belief update divides 0 by 0.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.observation.changed import changed_percentile_distances
from perception.observation.hausdorff import hausdorff_batched, percentile_distances
from perception.observation.scene import PredictedScene

DISTANCES = ("hausdorff", "percentile", "changed")


@dataclass(frozen=True)
class ObservationModelConfig:
    """Parameters of the point-cloud observation likelihood."""

    sigma: float = 1e-3
    """Standard deviation of the Gaussian on the distance, metres (the paper's 1e-3)."""
    distance: str = "changed"
    """``changed`` (default): the larger directed ``percentile``-th percentile, each direction over the points
    farther than ``change_radius`` from the before-action cloud only (``perception.observation.changed``; the
    caller passes that cloud); ``percentile``: the same over every point; ``hausdorff``: the paper's symmetric
    max distance (exact, batched). Hausdorff is decided by a few stray points, so at sigma = 1e-3 it carries
    no information; a whole-cloud percentile rarely sees the pulled link (a few percent of the cloud);
    ``changed`` ranks the true model first most often (measured: benchmarks/studies/obs_model_accuracy.py,
    docs/results.md)."""
    percentile: float = 95.0
    """Percentile (0, 100] of ``changed`` and ``percentile``; 95 tolerates newly exposed surfaces and
    segmentation bleed."""
    misfit_fraction: float = 0.0
    """Widen the noise by this fraction of the best particle's distance: sigma_eff^2 = sigma^2 + (f min_p d_p)^2
    over the particles scored together (``misfit_log_density``; 0: off). Where no hypothesis explains the
    cloud better than d_min (a segment holding body points, a hinge a few cm off), differences well under
    d_min are model error, not evidence; at sigma = 1e-3 a 1 mm difference at d = 3 cm is already 30 nats."""
    change_radius: float = 0.015
    """``changed`` only: distance (m) from every before-action point beyond which a point counts as changed;
    above the sampling gaps between a render and the belief's cloud (1.5x its 1 cm voxel); chosen on tuning
    seeds (docs/results.md)."""

    def __post_init__(self) -> None:
        if not self.sigma > 0:
            raise ValueError(f"ObservationModelConfig.sigma={self.sigma} must be > 0 (metres)")
        if self.distance not in DISTANCES:
            raise ValueError(f"ObservationModelConfig.distance={self.distance!r}, expected one of {DISTANCES}")
        if not self.misfit_fraction >= 0:
            raise ValueError(f"ObservationModelConfig.misfit_fraction={self.misfit_fraction} must be >= 0")
        if not 0 < self.percentile <= 100:
            raise ValueError(f"ObservationModelConfig.percentile={self.percentile} must be in (0, 100]")
        if not self.change_radius > 0:
            raise ValueError(f"ObservationModelConfig.change_radius={self.change_radius} must be > 0 (metres)")


def gaussian_log_density(distance: np.ndarray, sigma: float) -> np.ndarray:
    """log N(distance; 0, sigma^2), elementwise; finite for every finite distance."""
    distance = np.asarray(distance, dtype=np.float64)
    return -0.5 * (distance / sigma) ** 2 - np.log(sigma * np.sqrt(2.0 * np.pi))


def misfit_log_density(distance: np.ndarray, sigma: float, fraction: float = 1.0) -> np.ndarray:
    """log N(distance; 0, sigma_eff^2) with sigma_eff^2 = sigma^2 + (fraction x the smallest finite distance)^2:
    the Gaussian widened by the misfit no particle of the set avoids (infinite distances stay -inf)."""
    distance = np.asarray(distance, dtype=np.float64)
    finite = distance[np.isfinite(distance)]
    floor = fraction * float(finite.min()) if len(finite) else 0.0
    return gaussian_log_density(distance, float(np.hypot(sigma, floor)))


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

    def distances(self, observed: np.ndarray, scene: PredictedScene, before: np.ndarray | None = None) -> np.ndarray:
        """(P,) distance (metres) between ``observed`` (N, 3) world points and each particle's prediction;
        ``before`` (M, 3) world: the before-action cloud the predictions were moved from (``changed`` only)."""
        if self.config.distance == "hausdorff":
            return hausdorff_batched(observed, scene)
        if self.config.distance == "changed":
            if before is None:
                raise ValueError("ObservationModel: distance='changed' needs the before-action cloud (before=)")
            return changed_percentile_distances(observed, scene, before, self.config.change_radius,
                                                self.config.percentile)
        return percentile_distances(observed, scene, self.config.percentile)

    def log_likelihood(self, observed: np.ndarray, scene: PredictedScene, before: np.ndarray | None = None
                       ) -> np.ndarray:
        """(P,) float64 log Z(o | s_p, a); ``before`` as for ``distances``."""
        return self.log_density(self.distances(observed, scene, before))

    def log_density(self, distances: np.ndarray) -> np.ndarray:
        """(P,) log-likelihoods of one observation's (P,) distances (metres) under this config's noise."""
        if self.config.misfit_fraction > 0:
            return misfit_log_density(distances, self.config.sigma, self.config.misfit_fraction)
        return gaussian_log_density(distances, self.config.sigma)
