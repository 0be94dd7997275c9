"""Observation-model accuracy on SAPIEN renders: does the true model win the cloud update? (issue 6, section 3)

Per held-out generated object (``--families``, seeds from ``--first-seed`` >= 100000) and image size
(``--sizes``): the object stands in the judge's world (``JUDGE_SCENE``), one head camera pose is drawn as an
episode draws it (``sample_view``, the same pose for every size), the oracle belief (``--particles``; particle
0 holds the true joints, the others err by axis tilts of 15-40 degrees or a flipped joint type) is built from
that view, and per movable candidate link (first ``--links``) ``--pulls`` pulls are executed, each ONCE from
the rest state (PhysX pack/unpack: the world's holding drives pull a part back after a pull, so no pull
follows another): PullH at the face cell where the truth particle predicts the largest motion, then, for a
hinge, PullH at the best cell 0.4 or more away in v (a drawer's cells all move alike). No PullV: pulling a
closed flap straight down is normal to its hinge's motion there, and none of 8 PullV pulls on closed flaps
(doors 100000-100002, both sizes) moved the flap. A pull whose true link moves less than ``--min-motion`` m
(at the grasp) is skipped and counted. The cloud the judge returns is scored exactly as
``CloudUpdater.update`` scores it (each particle advanced by the domain, its amount maximised over
``amount_fractions``, visibility-aware prediction, observed points restricted to those seen before), once
per distance option of ``ObservationModelConfig`` (the predicted clouds are built once per case and shared
by the options); on each object's first case ``CloudUpdater.update`` itself is run with every option and the
largest log-likelihood difference reported (``max_loglik_diff_vs_cloud_updater``, 0 when they agree).

A particle whose joint of the pulled link equals the truth's (same type, axis within 1 degree, origin within
1 mm; e.g. one that differs only on another link) predicts the truth's cloud: it is not a rival. Per case and
distance: ``strict`` (truth's log-likelihood above every rival's), ``tie`` (equal to the best rival's),
``within_1_nat``, the truth's rank among rivals (1 + how many beat it), the truth's and the best rival's
distance (m), and the best rival's error (axis angle to the truth in degrees, or ``flip``). Prints one JSON
line (rates per distance and size, plus per-case rows with ``--rows``); ``--dump DIR`` also writes each case's
observed and predicted clouds (npz) for offline study.
"""
from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from perception.assets import load_partnet_mobility
from perception.assets.generator import generate_object
from perception.assets.layout import GeneratorConfig
from perception.belief.oracle import OracleConfig, oracle_belief
from perception.observation.likelihood import ObservationModel, ObservationModelConfig, gaussian_log_density
from perception.observation.scene import PredictedScene
from perception.observation.visibility import seen_before_mask
from perception.world.camera import CameraConfig, HeadCamera
from perception.world.scene import CabinetWorld
from perception.world.views import sample_view
from robot.cloud_update import CloudUpdater
from robot.config import ManipulationConfig
from robot.domain import ManipulationPOMDP
from robot.episode import initial_belief
from robot.judge import JUDGE_SCENE, SapienJudge
from robot.kinematics import PRISMATIC, REVOLUTE, move

TASK = {"drawers": "open_drawer", "doors": "open_door"}
GRASP_VALUES = (0.1, 0.3, 0.5, 0.7, 0.9)
"""Face coordinates (u and v) of the candidate grasp cells."""
DISTANCES = {
    "percentile95": ObservationModelConfig(distance="percentile"),
    "hausdorff": ObservationModelConfig(distance="hausdorff"),
    "changed": ObservationModelConfig(distance="changed"),
}
"""The distance options scored, by name."""


def predicted_cloud(updater: CloudUpdater, state) -> tuple[np.ndarray, np.ndarray]:
    """``CloudUpdater.predicted_points``: ((n, 3) world, (n,) bool moved)."""
    return updater.predicted_points(state)


def grasp_motion(domain: ManipulationPOMDP, controller: str, link: int, u: float, v: float) -> float:
    """How far (m) the truth particle predicts the grasp point at (u, v) moves under the pull."""
    state = domain.initial_state(0)
    q1 = domain.step(state, (f"{controller}:{link}", u, v), np.random.default_rng(0)).next_state[1]
    joint = domain.model.joints[0][link]
    point = domain.model.grasp_point(link, u, v)
    return float(np.linalg.norm(move(joint, q1[link] - state[1][link], point[None])[0] - point))


def pull_actions(domain: ManipulationPOMDP, link: int, count: int) -> list[tuple]:
    """Up to ``count`` pulls of ``link``: PullH at the cell the truth predicts moves most, then (hinges only:
    every cell of a drawer moves alike, a second pull would repeat the first) PullH at the best cell 0.4 or
    more away in v, where the lever and so the amount differ."""
    cells = [(u, v) for u in GRASP_VALUES for v in GRASP_VALUES]
    # millimetres, ties to the face centre: every cell of a drawer moves alike
    motion = np.array([round(grasp_motion(domain, "PullH", link, u, v), 3) - 1e-6 * np.hypot(u - 0.5, v - 0.5)
                       for u, v in cells])
    best = cells[int(np.argmax(motion))]
    actions = [(f"PullH:{link}",) + best]
    if domain.model.joints[0][link].kind == REVOLUTE:
        other = [c for c in range(len(cells)) if abs(cells[c][1] - best[1]) >= 0.4]
        actions.append((f"PullH:{link}",) + cells[max(other, key=lambda c: motion[c])])
    return actions[:count]


def _axis_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(abs(a @ b) / (np.linalg.norm(a) * np.linalg.norm(b)), -1.0, 1.0))))


def particle_errors(domain: ManipulationPOMDP, link: int) -> tuple[np.ndarray, list]:
    """(P,) bool: whether each particle's joint of ``link`` differs from the truth's (particle 0); and per
    particle its error: axis angle to the truth (degrees) or ``"flip"`` (other joint type)."""
    truth = domain.model.joints[0][link]
    rival, error = [], []
    for joints in domain.model.joints:
        j = joints[link]
        if j.kind != truth.kind:
            rival.append(True)
            error.append("flip")
            continue
        angle = _axis_angle_deg(j.axis, truth.axis) if j.kind in (PRISMATIC, REVOLUTE) else 0.0
        sign = float(np.sign(j.axis @ truth.axis))
        off = np.linalg.norm(np.cross(j.origin - truth.origin, truth.axis)) if j.kind == REVOLUTE else 0.0
        rival.append(angle > 1.0 or sign < 0 or off > 1e-3)
        error.append(round(angle, 2))
    return np.array(rival), error


def score_case(updater: CloudUpdater, action: tuple, cloud: np.ndarray, models: dict, dump: Path | None,
               rival: np.ndarray | None = None, error: list | None = None):
    """Per distance option: (P,) log-likelihood and distance of each particle at its best amount, as
    ``CloudUpdater.update`` computes them, from one set of predicted clouds."""
    domain = updater.domain
    link = int(action[0].split(":")[1])
    before = [domain.initial_state(i) for i in range(domain.model.num_particles)]
    after = [domain.step(s, action, np.random.default_rng(0)).next_state for s in before]
    flat = [c for b, a in zip(before, after) for c in updater.amount_candidates(b, a, link)]
    observed = cloud[seen_before_mask(cloud, updater.camera, updater.before_depth, updater.visibility)]
    predicted = [predicted_cloud(updater, s) for s in flat]
    clouds = [p for p, _ in predicted]
    alive = np.array([len(c) > 0 for c in clouds])
    scene = PredictedScene(tuple(c for c in clouds if len(c)), np.arange(alive.sum())[:, None],
                           np.tile(np.eye(4), (int(alive.sum()), 1, 1, 1)))
    if dump is not None:
        np.savez_compressed(dump, observed=observed, before=domain.model.belief.points,
                            predicted=np.concatenate(clouds),
                            moved=np.concatenate([m for _, m in predicted]),
                            sizes=np.array([len(c) for c in clouds]), num_amounts=len(updater.amount_fractions),
                            done=np.array([s[4] for s in after]),
                            rival=np.zeros(len(after), bool) if rival is None else rival,
                            error=np.array([str(e) for e in (error or [])]))
    out = {}
    for name, model in models.items():
        distances = np.full(len(flat), np.inf)
        t = time.perf_counter()
        distances[alive] = model.distances(observed, scene, before=domain.model.belief.points)
        seconds = time.perf_counter() - t
        loglik = gaussian_log_density(distances, model.config.sigma).reshape(len(after), -1)
        distances = distances.reshape(len(after), -1)
        best = loglik.argmax(axis=1)
        rows = np.arange(len(after))
        loglik, distances = loglik[rows, best], distances[rows, best]
        loglik = np.where([s[4] for s in after], -np.inf, loglik)
        out[name] = (loglik, distances, best, seconds)
    return out, len(observed)


def updater_agreement(updater: CloudUpdater, action: tuple, obs: tuple, models: dict) -> float:
    """Largest |log-likelihood| difference between ``score_case`` and ``CloudUpdater.update`` itself (built
    with each of ``models``' configs) on one case; 0 when the benchmark scores exactly as the update does."""
    mine, _ = score_case(updater, action, obs[1], models, None)
    worst = 0.0
    for name, model in models.items():
        own = CloudUpdater(updater.domain, updater.camera, updater.before_depth, model.config, updater.visibility,
                           updater.amount_fractions)
        _, info = own.update(initial_belief(updater.domain), action, obs, np.random.default_rng(0))
        ours, theirs = mine[name][0], info.log_likelihoods
        if not np.array_equal(np.isfinite(ours), np.isfinite(theirs)):
            return float("inf")
        both = np.isfinite(ours)
        worst = max(worst, float(np.abs(ours[both] - theirs[both]).max(initial=0.0)))
    return worst


def case_row(scores: dict, rival: np.ndarray, error: list) -> dict:
    """Per distance option: whether the truth wins, its rank, its and the best rival's distance / error."""
    row = {}
    for name, (loglik, distances, amount, seconds) in scores.items():
        rivals = np.nonzero(rival)[0]
        top = rivals[np.argmax(loglik[rivals])]
        row[name] = {"strict": bool(loglik[0] > loglik[top]), "tie": bool(loglik[0] == loglik[top]),
                     "within_1_nat": bool(loglik[0] >= loglik[top] - 1.0),
                     "rank": int(1 + (loglik[rivals] > loglik[0]).sum()),
                     "truth_distance": float(distances[0]), "best_rival_distance": float(distances[top]),
                     "best_rival": int(top), "best_rival_error": error[top],
                     "truth_amount": int(amount[0]), "loglik_margin": float(loglik[0] - loglik[top]),
                     "distance_ms": 1e3 * seconds}
    return row


def run_object(family: str, seed: int, sizes: list[int], args, models: dict, root: Path
               ) -> tuple[list[dict], list[float]]:
    """Every case of one object at every size; and, on its first scored case, ``updater_agreement``."""
    desc = load_partnet_mobility(generate_object(GeneratorConfig(family=family), seed, root))
    world = CabinetWorld(desc, JUDGE_SCENE)
    rest = world.scene.physx_system.pack()
    rng = np.random.default_rng(seed)
    pose = sample_view(world, CameraConfig(), rng)
    joints = [jt.child for jt in desc.movable_joints]
    rows, checked = [], []
    for size in sizes:
        world.scene.physx_system.unpack(rest)  # every belief, judge and pull starts from the rest state
        config = CameraConfig(width=size, height=size)
        camera = HeadCamera(world.scene, config, f"head{size}")
        camera.set_pose(pose)
        belief = oracle_belief(world, camera.capture(), OracleConfig(num_particles=args.particles),
                               np.random.default_rng([seed, 1]))
        domain = ManipulationPOMDP(belief, ManipulationConfig(task=TASK[family]))
        judge = SapienJudge(world, domain, None)
        updater = CloudUpdater(domain, belief.camera(0), judge.first.depth)
        for link in range(min(args.links, domain.model.num_links)):
            true_link = judge.link_of[link]
            if true_link not in joints:
                continue
            j = joints.index(true_link)
            rival, error = particle_errors(domain, link)
            if not rival.any():
                continue
            for action in pull_actions(domain, link, args.pulls):
                world.scene.physx_system.unpack(rest)
                q0 = world.get_joint_positions()[j]
                t = time.perf_counter()
                outcome = judge.execute(action)
                judge_s = time.perf_counter() - t
                dq = float(outcome.joint_positions[j] - q0)
                truth = domain.model.joints[0][link]
                point = domain.model.grasp_point(link, *action[1:])
                motion = float(np.linalg.norm(move(truth, dq, point[None])[0] - point))
                row = {"object": desc.name, "family": family, "seed": seed, "size": size, "link": link,
                       "true_link": true_link, "action": list(action), "joint_type": int(truth.kind),
                       "true_dq": dq, "grasp_motion_m": motion, "base_m": float(outcome.base_displacement),
                       "rivals": int(rival.sum()), "equivalent": int((~rival[1:]).sum()), "judge_s": judge_s}
                if outcome.observation[0] != "cloud" or motion < args.min_motion:
                    rows.append({**row, "skipped": True})
                    continue
                dump = None
                if args.dump:
                    name = f"{desc.name}_{size}_{link}_{action[0].replace(':', '')}_{action[1]:g}_{action[2]:g}"
                    dump = Path(args.dump) / f"{name}.npz"
                if not checked:  # once per object: the scores are CloudUpdater.update's own
                    checked.append(updater_agreement(updater, action, outcome.observation, models))
                t = time.perf_counter()
                scores, n_obs = score_case(updater, action, outcome.observation[1], models, dump, rival, error)
                rows.append({**row, "skipped": False, "observed_points": n_obs,
                             "score_s": time.perf_counter() - t, **case_row(scores, rival, error)})
    world.scene.physx_system.unpack(rest)
    return rows, checked


def summary(rows: list[dict], names: list[str], sizes: list[int]) -> dict:
    out = {}
    for size in sizes:
        cases = [r for r in rows if r["size"] == size and not r["skipped"]]
        per = {}
        for name in names:
            s = [r[name] for r in cases]
            lost = [x for x in s if not x["strict"]]
            per[name] = {
                "cases": len(s), "strict_rate": float(np.mean([x["strict"] for x in s])) if s else None,
                "ties": int(sum(x["tie"] for x in s)),
                "within_1_nat_rate": float(np.mean([x["within_1_nat"] for x in s])) if s else None,
                "mean_rank": float(np.mean([x["rank"] for x in s])) if s else None,
                "median_truth_distance_m": float(np.median([x["truth_distance"] for x in s])) if s else None,
                "median_best_rival_distance_m": float(np.median([x["best_rival_distance"] for x in s])) if s else None,
                "median_distance_ms": float(np.median([x["distance_ms"] for x in s])) if s else None,
                "losses_by_rival_error": sorted((str(x["best_rival_error"]) for x in lost), key=str)}
        out[str(size)] = per
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--families", nargs="+", default=["drawers", "doors"])
    parser.add_argument("--objects", type=int, default=6, help="objects per family")
    parser.add_argument("--first-seed", type=int, default=100000)
    parser.add_argument("--sizes", nargs="+", type=int, default=[128, 256])
    parser.add_argument("--particles", type=int, default=30)
    parser.add_argument("--links", type=int, default=2)
    parser.add_argument("--pulls", type=int, default=2)
    parser.add_argument("--min-motion", type=float, default=0.01, help="skip pulls moving the grasp less, m")
    parser.add_argument("--distances", nargs="+", default=list(DISTANCES), choices=list(DISTANCES))
    parser.add_argument("--rows", action="store_true", help="include every case's row in the JSON")
    parser.add_argument("--dump", default=None, help="write each case's clouds (npz) into this folder")
    parser.add_argument("--objects-dir", default=None, help="cache of generated objects (default: a temp dir)")
    args = parser.parse_args()
    if args.first_seed < 100000:
        parser.error("--first-seed must be >= 100000 (held-out: the detector trains on lower seeds)")
    if args.dump:
        Path(args.dump).mkdir(parents=True, exist_ok=True)
    models = {name: ObservationModel(DISTANCES[name]) for name in args.distances}
    root = Path(args.objects_dir or tempfile.mkdtemp(prefix="obs_model_accuracy_"))
    t0 = time.perf_counter()
    rows, checks = [], []
    for family in args.families:
        for seed in range(args.first_seed, args.first_seed + args.objects):
            got, checked = run_object(family, seed, args.sizes, args, models, root)
            rows.extend(got)
            checks.extend(checked)
    out = {"benchmark": "obs_model_accuracy", "objects": len(args.families) * args.objects,
           "config": {k: v for k, v in vars(args).items() if k not in ("rows", "dump", "objects_dir")},
           "cases": sum(not r["skipped"] for r in rows), "skipped": sum(r["skipped"] for r in rows),
           "rates": summary(rows, args.distances, args.sizes),
           "max_loglik_diff_vs_cloud_updater": max(checks, default=None),
           "total_s": time.perf_counter() - t0, "loadavg_1min": os.getloadavg()[0]}
    if args.rows:
        out["rows"] = rows
    print(json.dumps(out))


if __name__ == "__main__":
    main()
