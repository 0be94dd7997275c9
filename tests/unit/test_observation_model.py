"""The batched observation model: exact against the naive open3d loop, finite in log space, robust distance."""
from __future__ import annotations

import numpy as np
import pytest

from perception.observation.changed import changed_percentile_distances
from perception.observation.hausdorff import (
    directed_distances,
    hausdorff_batched,
    hausdorff_naive,
    percentile_distances,
)
from perception.observation.likelihood import (
    ObservationModel,
    ObservationModelConfig,
    gaussian_log_density,
    normalized_log_weights,
)
from perception.observation.scene import PredictedScene, static_and_links_scene


def _random_rigid(rng: np.random.Generator, scale: float) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    out = np.eye(4)
    out[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                   [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                   [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    out[:3, 3] = rng.normal(0, scale, 3)
    return out


def _random_scene(rng: np.random.Generator, particles: int = 12, slots: int = 3) -> PredictedScene:
    segments = tuple(rng.normal(0, 0.2, (int(rng.integers(20, 300)), 3)) for _ in range(4))
    index = rng.integers(-1, len(segments), (particles, slots))
    index[:, 0] = 0  # a shared body in every particle, so the shared-placement path runs too
    transforms = np.stack([[_random_rigid(rng, 0.1) for _ in range(slots)] for _ in range(particles)])
    transforms[:, 0] = np.eye(4)
    transforms[::3, 1] = transforms[0, 1]  # some placements repeat across particles
    index[::3, 1] = index[0, 1] if index[0, 1] >= 0 else 1
    return PredictedScene(segments, index, transforms)


@pytest.mark.parametrize("seed", range(6))
def test_batched_hausdorff_equals_naive_open3d_on_random_clouds(seed):
    rng = np.random.default_rng(seed)
    scene = _random_scene(rng)
    observed = rng.normal(0, 0.25, (int(rng.integers(1, 500)), 3))
    batched = hausdorff_batched(observed, scene)
    naive = hausdorff_naive(observed, [scene.particle_cloud(p) for p in range(scene.num_particles)])
    assert np.abs(batched - naive).max() <= 1e-9


def test_batched_hausdorff_equals_naive_when_observed_is_one_particle():
    rng = np.random.default_rng(7)
    static = rng.uniform(0, 0.5, (800, 3))
    link = rng.uniform(0, 0.3, (300, 3))
    transforms = np.stack([[_random_rigid(rng, 0.02)] for _ in range(30)])
    scene = static_and_links_scene(static, (link,), np.zeros((30, 1), np.int64), transforms)
    observed = scene.particle_cloud(4)[::2] + rng.normal(0, 1e-3, (550, 3))
    batched = hausdorff_batched(observed, scene)
    naive = hausdorff_naive(observed, [scene.particle_cloud(p) for p in range(30)])
    assert np.abs(batched - naive).max() <= 1e-9
    assert np.argmin(batched) == 4


def _mixed_scene(rng: np.random.Generator, particles: int = 16) -> PredictedScene:
    """Every placement kind the compiled passes tell apart: a body shared by most particles (not all: two
    groups of shared sets), a second placement shared by a third of them, own placements, empty slots, a
    one-point segment, particle 3 made only of shared placements and particle 6 holding the body twice."""
    segments = (rng.normal(0, 0.2, (1, 3)),) + tuple(rng.normal(0, 0.2, (int(rng.integers(20, 300)), 3))
                                                     for _ in range(3))
    index = rng.integers(-1, len(segments), (particles, 3))
    transforms = np.stack([[_random_rigid(rng, 0.1) for _ in range(3)] for _ in range(particles)])
    index[:, 0], transforms[:, 0] = 1, np.eye(4)
    index[1::4, 0], index[1::4, 1] = -1, 2  # these particles lack the shared body
    index[::3, 1], transforms[::3, 1] = 3, transforms[0, 1]
    index[3, 2] = -1  # particle 3: the body and the repeated placement only
    index[6, 2], transforms[6, 2] = 1, np.eye(4)  # particle 6 holds the body twice
    return PredictedScene(segments, index, transforms)


@pytest.mark.parametrize("seed", range(8))
def test_compiled_batched_hausdorff_equals_naive_on_mixed_placements(seed):
    rng = np.random.default_rng(100 + seed)
    scene = _mixed_scene(rng)
    count = 1 if seed % 4 == 0 else int(rng.integers(2, 800))  # a single-point cloud too
    observed = rng.normal(0, 0.25, (count, 3)) + (rng.normal(0, 0.3, 3) if seed % 2 else 0.0)
    stats: dict = {}
    batched = hausdorff_batched(observed, scene, stats)
    naive = hausdorff_naive(observed, [scene.particle_cloud(p) for p in range(scene.num_particles)])
    assert np.abs(batched - naive).max() <= 1e-9
    assert stats["shared"] > 0 and stats["obs"] + stats["pred"] > 0


def test_compiled_batched_hausdorff_without_any_shared_placement():
    rng = np.random.default_rng(11)
    segments = (rng.uniform(0, 0.3, (400, 3)), rng.uniform(0, 0.2, (1, 3)))
    transforms = np.stack([[_random_rigid(rng, 0.05), _random_rigid(rng, 0.05)] for _ in range(3)])
    scene = PredictedScene(segments, np.array([[0, 1], [0, -1], [-1, 1]]), transforms)  # every placement own
    observed = rng.uniform(0, 0.3, (300, 3))
    naive = hausdorff_naive(observed, [scene.particle_cloud(p) for p in range(3)])
    assert np.abs(hausdorff_batched(observed, scene) - naive).max() <= 1e-9


@pytest.mark.parametrize("seed", range(3))
def test_compiled_percentile_equals_numpy_percentile_of_every_distance(seed):
    rng = np.random.default_rng(200 + seed)
    scene = _mixed_scene(rng, particles=10)
    observed = rng.normal(0, 0.25, (int(rng.integers(1, 400)), 3))
    obs_side, pred_side = directed_distances(observed, scene)
    for percentile in (50.0, 95.0, 99.5, 100.0):
        expected = [max(np.percentile(a, percentile), np.percentile(b, percentile))
                    for a, b in zip(obs_side, pred_side)]
        assert np.abs(percentile_distances(observed, scene, percentile) - expected).max() <= 1e-9


def test_compiled_kernels_are_recompiled_when_kdtree_changes():
    """numba's cache only tracks each function's own file: kernels.py pins kdtree.py's hash (see KDTREE_SHA1)."""
    import hashlib
    from pathlib import Path

    from perception.observation import kdtree, kernels

    digest = hashlib.sha1(Path(kdtree.__file__).read_bytes()).hexdigest()[:12]
    assert kernels.KDTREE_SHA1 == digest, (
        f"kdtree.py changed: set KDTREE_SHA1 = {digest!r} in kernels.py, so that numba recompiles the kernels "
        "instead of loading machine code cached with the old kdtree functions")


def test_log_likelihood_stays_finite_for_far_off_particles_with_paper_sigma():
    rng = np.random.default_rng(1)
    segment = rng.normal(0, 0.1, (200, 3))
    transforms = np.tile(np.eye(4), (3, 1, 1, 1))
    transforms[1, 0, :3, 3] = [5.0, 0, 0]
    transforms[2, 0, :3, 3] = [500.0, 0, 0]
    scene = PredictedScene((segment,), np.zeros((3, 1), np.int64), transforms)
    for distance in ("hausdorff", "percentile", "changed"):
        model = ObservationModel(ObservationModelConfig(sigma=1e-3, distance=distance))
        loglik = model.log_likelihood(segment, scene, before=segment)
        assert np.isfinite(loglik).all() and loglik[0] > loglik[1] > loglik[2]
        weights = normalized_log_weights(loglik)
        assert np.isfinite(weights).all() and np.isclose(np.exp(weights).sum(), 1.0)
        assert np.exp(loglik[1]) == 0.0  # why log space: the linear likelihood underflows


def test_gaussian_log_density_matches_the_closed_form():
    d, sigma = np.array([0.0, 1e-3, 0.05]), 1e-3
    expected = np.log(np.exp(-0.5 * (d[:2] / sigma) ** 2) / (sigma * np.sqrt(2 * np.pi)))
    assert np.allclose(gaussian_log_density(d, sigma)[:2], expected)
    assert np.isclose(gaussian_log_density(d, sigma)[2], -1250.0 - np.log(sigma * np.sqrt(2 * np.pi)))


def test_percentile_distance_is_hausdorff_at_100_and_ignores_a_small_outlier_fraction():
    rng = np.random.default_rng(2)
    segment = rng.uniform(0, 0.3, (1000, 3))
    scene = PredictedScene((segment,), np.zeros((1, 1), np.int64), np.eye(4)[None, None])
    observed = np.concatenate([segment[::2], rng.uniform(0, 0.3, (25, 3)) + [0, 0, 1.0]])  # 5% far outliers
    assert np.isclose(percentile_distances(observed, scene, 100.0)[0], hausdorff_batched(observed, scene)[0])
    assert hausdorff_batched(observed, scene)[0] > 0.7
    assert percentile_distances(observed, scene, 90.0)[0] < 0.05  # the 5% outliers are ignored
    assert percentile_distances(observed, scene, 99.0)[0] > 0.7  # ... but not at a percentile they exceed


def test_bad_inputs_name_what_is_wrong():
    segment = np.zeros((3, 3))
    scene = PredictedScene((segment,), np.zeros((1, 1), np.int64), np.eye(4)[None, None])
    with pytest.raises(ValueError, match="empty"):
        hausdorff_batched(np.zeros((0, 3)), scene)
    with pytest.raises(ValueError, match="predict no points"):
        PredictedScene((segment,), -np.ones((1, 1), np.int64), np.eye(4)[None, None])
    with pytest.raises(ValueError, match="sigma"):
        ObservationModelConfig(sigma=0.0)
    with pytest.raises(ValueError, match="distance"):
        ObservationModelConfig(distance="chamfer")
    with pytest.raises(ValueError, match="change_radius"):
        ObservationModelConfig(distance="changed", change_radius=0.0)
    with pytest.raises(ValueError, match="before"):
        ObservationModel(ObservationModelConfig(distance="changed")).distances(segment, scene)
    with pytest.raises(ValueError, match="before cloud"):
        changed_percentile_distances(segment, scene, np.zeros((0, 3)), 0.01, 95.0)
    with pytest.raises(ValueError, match="particle depletion"):
        normalized_log_weights(np.array([-np.inf, -np.inf]))


def _changed_reference(observed: np.ndarray, clouds: list[np.ndarray], before: np.ndarray, radius: float,
                       percentile: float) -> np.ndarray:
    """Brute force: every pairwise distance of the materialised clouds, the changed points selected by hand."""
    def nearest(a, b):
        return np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2)).min(axis=1)

    def pct(values):
        return np.percentile(values, percentile) if len(values) else 0.0

    obs_changed = nearest(observed, before) > radius
    return np.array([max(pct(nearest(observed[obs_changed], c)) if obs_changed.any() else 0.0,
                         pct(nearest(c[nearest(c, before) > radius], observed))) for c in clouds])


@pytest.mark.parametrize("seed", range(4))
def test_changed_distance_equals_brute_force_on_random_clouds(seed):
    rng = np.random.default_rng(300 + seed)
    scene = _mixed_scene(rng, particles=8)
    before = rng.normal(0, 0.2, (int(rng.integers(1, 300)), 3))
    observed = np.concatenate([before[: len(before) // 2] + rng.normal(0, 1e-3, (len(before) // 2, 3)),
                               rng.normal(0, 0.25, (int(rng.integers(1, 200)), 3))])
    clouds = [scene.particle_cloud(p) for p in range(scene.num_particles)]
    for radius, percentile in ((0.01, 95.0), (0.05, 50.0), (0.03, 100.0)):
        expected = _changed_reference(observed, clouds, before, radius, percentile)
        got = changed_percentile_distances(observed, scene, before, radius, percentile)
        assert np.abs(got - expected).max() <= 1e-12
        model = ObservationModel(ObservationModelConfig(distance="changed", change_radius=radius,
                                                        percentile=percentile))
        assert np.array_equal(model.distances(observed, scene, before), got)


def test_changed_distance_sees_a_small_moved_link_that_the_whole_cloud_percentile_ignores():
    """The 128 px failure of ``percentile``: a link 4% of the cloud, a rival that moves it 2 cm sideways."""
    rng = np.random.default_rng(5)
    body = rng.uniform(0, 1.0, (2400, 3)) * [1.0, 1.0, 0.0]  # the unchanged body, the table plane z = 0
    link = rng.uniform(0, 0.2, (100, 3)) * [1.0, 1.0, 0.0] + [0.4, 0.4, 0.3]
    moved = np.array([0.0, 0.0, 0.05])  # the truth: the link 5 cm up; the rival also 2 cm along x
    observed = np.concatenate([body, link + moved])
    transforms = np.tile(np.eye(4), (3, 2, 1, 1))
    transforms[0, 1, :3, 3], transforms[1, 1, :3, 3] = moved, moved + [0.02, 0.0, 0.0]  # particle 2: unmoved
    scene = static_and_links_scene(body, (link,), np.zeros((3, 1), np.int64), transforms[:, 1:])
    before = np.concatenate([body, link])
    whole = percentile_distances(observed, scene, 95.0)
    assert np.all(whole == 0.0)  # every particle ties with the truth: the link is below the 5% tail
    changed = ObservationModel(ObservationModelConfig(distance="changed", change_radius=0.015))
    d = changed.distances(observed, scene, before)
    assert d[0] == 0.0 and d[1] > 0.01 and d[2] > 0.04  # the rival 2 cm off, the unmoved link 5 cm
    loglik = changed.log_likelihood(observed, scene, before)
    assert np.isfinite(loglik).all() and loglik[0] > loglik[1] > loglik[2]
    nothing_moved = changed.distances(before, scene, before)  # no observed change: only predictions count
    assert nothing_moved[2] == 0.0 and nothing_moved[0] > 0.0


def test_misfit_fraction_widens_the_noise_by_the_best_particles_distance():
    """At sigma = 1 mm, 3 cm misfits 3 mm apart are ~100 nats apart; with the best particle's 3.3 cm added to
    the noise they are a tenth of a nat apart, while a 13 cm miss stays decisive and an infinite one -inf."""
    from perception.observation.likelihood import (ObservationModel, ObservationModelConfig, gaussian_log_density,
                                                   misfit_log_density)

    d = np.array([0.033, 0.036, 0.13, np.inf])
    plain = gaussian_log_density(d, 1e-3)
    assert plain[0] - plain[1] > 100
    wide = misfit_log_density(d, 1e-3)
    assert 0 < wide[0] - wide[1] < 0.2 and wide[0] - wide[2] > 5 and wide[3] == -np.inf
    assert np.allclose(misfit_log_density(np.array([0.0, 0.002]), 1e-3), gaussian_log_density(np.array([0.0, 0.002]), 1e-3))
    assert np.array_equal(ObservationModel(ObservationModelConfig(misfit_fraction=1.0)).log_density(d), wide)
    quarter = ObservationModel(ObservationModelConfig(misfit_fraction=0.25)).log_density(d)
    assert wide[0] - wide[1] < quarter[0] - quarter[1] < plain[0] - plain[1]
    with pytest.raises(ValueError, match="misfit_fraction"):
        ObservationModelConfig(misfit_fraction=-0.1)
    assert np.array_equal(ObservationModel(ObservationModelConfig()).log_density(d), plain)
