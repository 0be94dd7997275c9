"""Kinematic vs physics dynamics backend against the judge (issue 7, section 1).

Fixed cases (``backend_cases.py``): generated objects of the given families and
seeds; per object the first ``--links`` candidate links; per link an Open executing each hypothesis of an
oracle belief (truth, axis tilted by 10/20/30/40 degrees, type-flipped) and PullH / PullV / Push at the face
centre (``--pull-grasps`` adds other face cells: near a hinge a 15 N pull cannot beat the holding drive).
Each case runs (a) in the judge (SAPIEN, the TRUE object in ``judge.JUDGE_SCENE``; ``--judge-hold-limit``
overrides its holding drives, mirrored by both backends' ``ManipulationConfig.hold_force``), (b) in the
kinematic backend on the truth particle, (c) in the physics backend on the truth particle. Prints one JSON
line: per backend the agreement with the judge on the outcome class (base moved > ``base_limit``), on the
final joint value (within 2 cm / 5 degrees), the mean |base difference| (m), ms per outcome; their speed
ratio; and the kinematic agreement for each ``--slack-grid`` value (the base drag is ``max(gap - slack, 0)``,
so one run at slack 0 gives all). ``--dump`` writes every case's numbers as JSON lines; ``--open-*`` /
``--slack`` / ``--base-mass`` / ``--joint-friction`` override the ``ManipulationConfig`` the three executors
share.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import tempfile
import time

import numpy as np

from backend_cases import TILTS_DEG, fixed_cases, judged_object, run_case
from robot.config import ManipulationConfig
from robot.judge import JUDGE_SCENE
from robot.physics_backend import PhysicsBackend, PhysicsBackendConfig

JOINT_TOLERANCE = {False: 0.02, True: np.deg2rad(5.0)}
"""Final joint values agree within 2 cm (prismatic) / 5 degrees (revolute)."""


def agreement(rows: list[dict], backend: str, limit: float) -> dict:
    judge = np.array([r["judge"] for r in rows])
    ours = np.array([r[backend] for r in rows])
    tol = np.array([JOINT_TOLERANCE[r["revolute"]] for r in rows])
    seconds = np.array([r["seconds"][backend] for r in rows])
    return {"outcome_class": float(np.mean((judge[:, 1] > limit) == (ours[:, 1] > limit))),
            "joint_value": float(np.mean(np.abs(judge[:, 0] - ours[:, 0]) <= tol)),
            "mean_abs_base_diff_m": float(np.mean(np.abs(judge[:, 1] - ours[:, 1]))),
            "false_drag": int(np.sum((judge[:, 1] <= limit) & (ours[:, 1] > limit))),
            "missed_drag": int(np.sum((judge[:, 1] > limit) & (ours[:, 1] <= limit))),
            "ms_per_outcome": float(1e3 * seconds.mean()),
            "ms_per_outcome_open": float(1e3 * seconds[[r["open"] for r in rows]].mean()),
            "ms_per_outcome_pull": float(1e3 * seconds[[not r["open"] for r in rows]].mean())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--families", nargs="+", default=["drawers", "doors"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3])
    parser.add_argument("--links", type=int, default=2, help="candidate links per object")
    parser.add_argument("--physics-timestep", type=float, default=PhysicsBackendConfig.timestep)
    parser.add_argument("--tilts", nargs="+", type=float, default=list(TILTS_DEG), help="axis errors, degrees")
    parser.add_argument("--judge-hold-limit", type=float, default=JUDGE_SCENE.hold_force_limit,
                        help="SceneConfig.hold_force_limit of the judge's world (N / N m), mirrored by "
                             "ManipulationConfig.hold_force of both backends")
    parser.add_argument("--slack-grid", nargs="+", type=float, default=[0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06,
                                                                        0.08, 0.1])
    parser.add_argument("--base-mass", type=float, default=None, help="override ManipulationConfig.base_mass, kg")
    parser.add_argument("--slack", type=float, default=None, help="override ManipulationConfig.slack, m")
    parser.add_argument("--joint-friction", type=float, default=None,
                        help="override ManipulationConfig.joint_friction (the pulls' model of the joint friction)")
    parser.add_argument("--open-force", type=float, default=None, help="override ManipulationConfig.open_force, N")
    parser.add_argument("--open-stiffness", type=float, default=None,
                        help="override ManipulationConfig.open_stiffness, N/m")
    parser.add_argument("--open-damping", type=float, default=None,
                        help="override ManipulationConfig.open_damping, N s/m")
    parser.add_argument("--open-rotational-stiffness", type=float, default=None,
                        help="override ManipulationConfig.open_rotational_stiffness, N m/rad")
    parser.add_argument("--open-rotational-damping", type=float, default=None,
                        help="override ManipulationConfig.open_rotational_damping, N m s/rad")
    parser.add_argument("--open-torque", type=float, default=None, help="override ManipulationConfig.open_torque, N m")
    parser.add_argument("--pull-grasps", nargs="+", default=["0.5,0.5"],
                        help="face coordinates u,v of the pulls of every link (default: the face centre)")
    parser.add_argument("--dump", default=None, help="write per-case rows (JSON lines) here")
    parser.add_argument("--objects-dir", default=None, help="cache of generated objects (default: a temp dir)")
    args = parser.parse_args()

    names = ("base_mass", "slack", "joint_friction", "open_force", "open_stiffness", "open_damping",
             "open_rotational_stiffness", "open_rotational_damping", "open_torque")
    overrides = {k: getattr(args, k) for k in names if getattr(args, k) is not None}
    config = dataclasses.replace(ManipulationConfig(), hold_force=args.judge_hold_limit, **overrides)
    at_zero = dataclasses.replace(config, slack=0.0)  # gap per case, any slack applied afterwards
    grasps = [tuple(float(v) for v in g.split(",")) for g in args.pull_grasps]
    root = args.objects_dir or tempfile.mkdtemp(prefix="manipulation_backends_")
    rows, setup, builds = [], [], []
    t_all = time.perf_counter()
    for family in args.families:
        for seed in args.seeds:
            t = time.perf_counter()
            scene = dataclasses.replace(JUDGE_SCENE, hold_force_limit=args.judge_hold_limit)
            obj = judged_object(family, seed, root, at_zero, scene=scene,
                                tilts_deg=tuple(args.tilts))
            setup.append(time.perf_counter() - t)
            physics = PhysicsBackend(obj.domain.model, config, PhysicsBackendConfig(timestep=args.physics_timestep))
            t = time.perf_counter()
            physics.world(0)  # the truth particle's scene; its build time is reported apart from outcomes
            builds.append(time.perf_counter() - t)
            for case in fixed_cases(obj, list(range(min(args.links, obj.domain.model.num_links))), grasps):
                r = run_case(obj, case, physics)
                gap = r.kinematic[1]
                rows.append({"object": obj.name, "case": case.label, "link": case.link, "revolute": r.revolute,
                             "action": list(case.action),
                             "open": not case.label.startswith(("PullH", "PullV", "Push")),
                             "judge": list(r.judge), "gap": gap,
                             "kinematic": [r.kinematic[0], max(gap - config.slack, 0.0)],
                             "physics": list(r.physics), "seconds": r.seconds})
    if args.dump:
        with open(args.dump, "w") as f:
            for row in rows:
                f.write(json.dumps(row) + "\n")
    limit = config.base_limit
    kin, phys = agreement(rows, "kinematic", limit), agreement(rows, "physics", limit)
    judge = np.array([r["judge"][1] for r in rows])
    gaps = np.array([r["gap"] for r in rows])
    grid = {f"{s:g}": {"outcome_class": float(np.mean((judge > limit) == (np.maximum(gaps - s, 0) > limit))),
                       "mean_abs_base_diff_m": float(np.mean(np.abs(judge - np.maximum(gaps - s, 0))))}
            for s in args.slack_grid}
    print(json.dumps({
        "benchmark": "manipulation_backends", "cases": len(rows), "objects": len(setup),
        "judge_dragged_cases": int((judge > limit).sum()),
        "config": {"slack": config.slack, "open_force": config.open_force, "open_stiffness": config.open_stiffness,
                   "open_damping": config.open_damping, "open_rotational_stiffness": config.open_rotational_stiffness,
                   "open_rotational_damping": config.open_rotational_damping, "open_torque": config.open_torque,
                   "pull_force": config.pull_force, "joint_friction": config.joint_friction,
                   "base_mass": config.base_mass, "physics_timestep": args.physics_timestep,
                   "tilts_deg": args.tilts, "judge_hold_limit": args.judge_hold_limit,
                   "families": args.families, "seeds": args.seeds, "links": args.links, "pull_grasps": grasps},
        "kinematic": kin, "physics": phys,
        "speed_ratio_physics_over_kinematic": phys["ms_per_outcome"] / kin["ms_per_outcome"],
        "judge_ms_per_outcome": float(1e3 * np.mean([r["seconds"]["judge"] for r in rows])),
        "physics_build_ms": float(1e3 * np.mean(builds)),
        "kinematic_by_slack": grid, "setup_s_per_object": float(np.mean(setup)),
        "total_s": time.perf_counter() - t_all, "loadavg_1min": os.getloadavg()[0]}))


if __name__ == "__main__":
    main()
