"""Observation-model speed: 100 particles against one observed cloud (issue 6, section 2).

The belief is shaped like a kinematic-model belief after one pull: every particle predicts the same static
cabinet body (3,500 points) plus one moved part (1,500 points, one of 4 detected segments) placed by its own
joint hypothesis (prismatic or revolute, random axis error and amount), ~5,000 predicted points each; the
observed cloud is the true particle's prediction voxel-downsampled to ~2,000 points with 1 mm noise.
Prints one JSON line: batched and naive (open3d pairs, both directions) times in ms, best of ``--repeats``,
and the largest |batched - naive| Hausdorff difference, all from the same run. Each batched (and percentile)
repeat gets a freshly built scene, so the per-scene segment trees are paid as they are in use (one scene per
belief update). ``compile_s``: the first call (numba JIT compile, or loading it from the on-disk cache:
``jit_cache_hits``), excluded from the timings.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from perception.observation import kernels
from perception.observation.hausdorff import hausdorff_batched, hausdorff_naive, percentile_distances
from perception.observation.likelihood import ObservationModel, ObservationModelConfig
from perception.observation.scene import static_and_links_scene


def _plane(rng: np.random.Generator, n: int, origin, u, v) -> np.ndarray:
    """About ``n`` points on the parallelogram origin + a u + b v, on a jittered grid (as a depth image's
    back-projection is: regular, not uniformly random, so nearest-neighbour gaps stay near the spacing)."""
    u, v = np.asarray(u, float), np.asarray(v, float)
    ratio = np.linalg.norm(u) / max(np.linalg.norm(v), 1e-9)
    nu = max(1, int(round(np.sqrt(n * ratio))))
    nv = max(1, int(round(n / nu)))
    a, b = np.meshgrid((np.arange(nu) + 0.5) / nu, (np.arange(nv) + 0.5) / nv, indexing="ij")
    a = a.reshape(-1, 1) + rng.uniform(-0.2, 0.2, (nu * nv, 1)) / nu
    b = b.reshape(-1, 1) + rng.uniform(-0.2, 0.2, (nu * nv, 1)) / nv
    return np.asarray(origin) + a * u + b * v


def _voxel_subsample(points: np.ndarray, count: int) -> np.ndarray:
    """One point per voxel, with the voxel edge searched so that about ``count`` points remain."""
    lo, hi = 1e-4, 1.0
    for _ in range(30):
        edge = np.sqrt(lo * hi)
        keep = np.unique(np.floor(points / edge).astype(np.int64), axis=0, return_index=True)[1]
        lo, hi = (edge, hi) if len(keep) > count else (lo, edge)
    return points[np.sort(keep)]


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis / np.linalg.norm(axis)
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def make_belief(rng: np.random.Generator, num_particles: int = 100, num_static: int = 3500, num_link: int = 1500,
                num_segments: int = 4, num_observed: int = 2000):
    """(observed (N, 3), scene, materialised clouds) for the benchmark and the tests, world frame, metres."""
    w, h, d = 0.6, 0.8, 0.5  # cabinet width (y), height (z), depth (x); front face at x = 0 facing -x
    faces = [((0, 0, 0), (0, w, 0), (0, 0, 0.3)), ((0, 0, 0.6), (0, w, 0), (0, 0, 0.2)),  # front frame
             ((0, 0, 0), (d, 0, 0), (0, 0, h)), ((0, w, 0), (d, 0, 0), (0, 0, h)), ((0, 0, h), (d, 0, 0), (0, w, 0))]
    areas = np.array([np.linalg.norm(np.cross(f[1], f[2])) for f in faces])
    static = np.concatenate([_plane(rng, int(num_static * a / areas.sum()), *f) for f, a in zip(faces, areas)])
    segments = []
    for _ in range(num_segments):  # detected drawer fronts differ by a few mm of segmentation
        e = rng.uniform(-0.01, 0.01, 4)
        segments.append(np.concatenate([_plane(rng, num_link // 2, (0, e[0], 0.3 + e[1]), (0, w + e[2], 0), (0, 0, 0.3 + e[3])),
                                        _plane(rng, num_link - num_link // 2, (0, 0, 0.3), (d * 0.8, 0, 0), (0, w, 0))]))
    links = rng.integers(0, num_segments, (num_particles, 1))
    transforms = np.tile(np.eye(4), (num_particles, 1, 1, 1))
    for p in range(num_particles):
        if rng.random() < 0.5:  # prismatic, axis near -x
            axis = np.array([-1.0, 0, 0]) + rng.normal(0, 0.15, 3)
            transforms[p, 0, :3, 3] = rng.uniform(0.0, 0.2) * axis / np.linalg.norm(axis)
        else:  # revolute about a vertical or horizontal edge of the front
            axis = np.array([0, 0, 1.0]) if rng.random() < 0.5 else np.array([0, 1.0, 0])
            pivot = np.array([0.0, rng.choice([0, w]), 0.3])
            rot = _rotation(axis + rng.normal(0, 0.1, 3), rng.uniform(-1.0, 1.0))
            transforms[p, 0, :3, :3] = rot
            transforms[p, 0, :3, 3] = pivot - rot @ pivot
    transforms[0, 0] = np.eye(4)
    transforms[0, 0, 0, 3] = -0.12  # particle 0 is the truth: drawer pulled 12 cm along -x
    scene = static_and_links_scene(static, tuple(segments), links, transforms)
    truth = scene.particle_cloud(0)
    observed = _voxel_subsample(truth, num_observed)
    observed = observed + rng.normal(0, 1e-3, observed.shape)
    return observed, scene, [scene.particle_cloud(p) for p in range(num_particles)]


def _best_ms(fn, repeats: int, setup=lambda: None) -> tuple[float, object]:
    """Best wall time (ms) of ``fn(setup())`` over ``repeats`` calls (``setup`` untimed), and the last result."""
    best, out = np.inf, None
    for _ in range(repeats):
        arg = setup()
        start = time.perf_counter()
        out = fn(arg)
        best = min(best, time.perf_counter() - start)
    return best * 1e3, out


def _cache_hits() -> int:
    """Compiled kernels loaded from numba's on-disk cache in this process (0: all compiled now)."""
    return sum(sum(getattr(kernels, name).stats.cache_hits.values())
               for name in ("hausdorff_pass", "percentile_pass", "shared_to_obs", "shared_from_obs"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    observed, scene, clouds = make_belief(np.random.default_rng(args.seed))

    def fresh_scene():
        return static_and_links_scene(scene.segments[0], scene.segments[1:], scene.segment_index[:, 1:] - 1,
                                      scene.transforms[:, 1:])

    start = time.perf_counter()
    hausdorff_batched(observed, fresh_scene())
    compile_s = time.perf_counter() - start
    start = time.perf_counter()
    percentile_distances(observed, fresh_scene(), 95.0)
    compile_percentile_s = time.perf_counter() - start
    build_ms, _ = _best_ms(lambda _: fresh_scene(), 3)
    batched_ms, batched = _best_ms(lambda s: hausdorff_batched(observed, s), args.repeats, fresh_scene)
    naive_ms, naive = _best_ms(lambda _: hausdorff_naive(observed, clouds), max(1, args.repeats // 3))
    p95_ms, _ = _best_ms(lambda s: percentile_distances(observed, s, 95.0), 3, fresh_scene)
    model = ObservationModel(ObservationModelConfig(distance="hausdorff"))
    loglik = model.log_likelihood(observed, scene)
    print(json.dumps({
        "batched_ms": round(batched_ms, 3), "naive_ms": round(naive_ms, 3),
        "max_abs_diff": float(np.abs(batched - naive).max()), "speedup": round(naive_ms / batched_ms, 1),
        "scene_build_ms": round(build_ms, 3), "percentile95_ms": round(p95_ms, 3),
        "compile_s": round(compile_s, 3), "compile_percentile_s": round(compile_percentile_s, 3),
        "jit_cache_hits": _cache_hits(),
        "particles": scene.num_particles, "observed_points": len(observed),
        "predicted_points_mean": float(np.mean([len(c) for c in clouds])),
        "true_particle_is_argmax": bool(np.argmax(loglik) == 0), "loglik_finite": bool(np.isfinite(loglik).all()),
    }))


if __name__ == "__main__":
    main()
