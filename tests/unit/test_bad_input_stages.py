"""Bad stage input fails before any work, with a message naming the field, its value and what is allowed.

One row per probe of the hardening issue (and more): each stage's ``run(cfg)`` is called in-process on a
config composed with Hydra's compose API, and must raise before writing anything into its output folder.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import MissingConfigException

from pipeline import (belief, belief_coverage, collect_interactions, eval_affordance, eval_detector, evaluate, plan,
                      preview, render, run, train_affordance, train_detector)
from pipeline.files import json_line, write_json_atomic

REPO = Path(__file__).resolve().parents[2]
EXPERIMENTS = sorted(p.stem for p in (REPO / "conf" / "experiment").glob("*.yaml"))
STAGES = {"render": render, "train_detector": train_detector, "collect_interactions": collect_interactions,
          "train_affordance": train_affordance, "belief": belief, "belief_coverage": belief_coverage,
          "eval_detector": eval_detector, "eval_affordance": eval_affordance, "plan": plan, "preview": preview,
          "run": run}


def compose_stage(stage: str, overrides: list[str]):
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        return compose(stage, overrides=overrides)


def one_frame_dataset(root: Path) -> Path:
    """A manifest that passes ``read_manifest`` (1 frame; never loaded: the row fails first)."""
    root.mkdir(parents=True)
    (root / "manifest.json").write_text(json.dumps({"config_hash": "x", "complete": True, "frames": 1,
                                                    "shards": [{"index": 0, "path": "shards/shard_00000"}]}))
    return root


def empty_dataset(root: Path) -> Path:
    """A stage dataset whose one complete shard holds 0 frames (what render views=0 used to write)."""
    (root / "shards" / "shard_00000").mkdir(parents=True)
    (root / "shards" / "shard_00000" / "summary.json").write_text(json.dumps({"frames": 0, "objects": []}))
    manifest = {"config_hash": "x", "config": {}, "num_shards": 1, "complete": True, "frames": 0, "objects": [],
                "shards": [{"index": 0, "path": "shards/shard_00000", "frames": 0, "objects": []}]}
    (root / "manifest.json").write_text(json.dumps(manifest))
    return root


# (stage, overrides, error type, message pattern); {tmp}: the test's folder, {out}: the stage's output folder
ROWS = [
    # 1. zero and negative sizes
    ("render", ["object=drawers", "num_objects=1", "views=0"], ValueError, r"RenderJob\.views=0 must be an integer >= 1"),
    ("render", ["views=-2"], ValueError, r"RenderJob\.views=-2"),
    ("render", ["num_objects=-1"], ValueError, r"RenderJob\.num_objects=-1"),
    ("render", ["configs=0"], ValueError, r"RenderJob\.configs=0"),
    ("render", ["num_shards=0"], ValueError, r"RenderJob\.num_shards=0"),
    ("render", ["open_probability=1.5"], ValueError, r"RenderJob\.open_probability=1\.5 must be in \[0, 1\]"),
    ("render", ["shard=-1"], ValueError, r"shard=-1: must be in 0\.\.1 \(num_shards=2\)"),
    ("render", ["num_shards=2", "shard=2"], ValueError, r"shard=2: must be in 0\.\.1"),
    ("render", ["object=partnet_mobility", "object.path={tmp}/nothing"], ValueError,
     r"object\.path=.*nothing: not a PartNet-Mobility folder"),
    # real object sets (the object group): a root without objects, an unknown id, both path and root
    ("render", ["object=partnet_mobility", "object.root={tmp}"], ValueError,
     r"object\.root=.*: no subfolder holds a mobility\.urdf"),
    ("render", ["object=partnet_mobility", "object.root={tmp}/nowhere"], ValueError, r"object\.root=.*nowhere: no such"),
    ("render", ["object=partnet_mobility", "object.root={tmp}", "object.ids=[99999]"], ValueError,
     r"object\.ids \(99999 under object\.root=.*\)=.*99999: not a PartNet-Mobility folder"),
    ("render", ["object=partnet_mobility", "object.path={tmp}", "object.root={tmp}"], ValueError,
     r"object\.path=.*, object\.root=.*: give exactly one"),
    ("render", ["object=partnet_mobility"], ValueError, r"object\.path=None, object\.root=None: give exactly one"),
    ("render", ["object=partnet_mobility", "object.root={tmp}/real", "object.height=0"], ValueError,
     r"object: RealSizeConfig\.height=0\.0: must be > 0"),
    ("collect_interactions", ["object=partnet_mobility", "object.root={tmp}"], ValueError,
     r"object\.root=.*: no subfolder holds a mobility\.urdf"),
    ("collect_interactions", ["object=partnet_mobility", "object.root={tmp}", "object.ids=[99999]"], ValueError,
     r"object\.ids \(99999 under object\.root="),
    ("collect_interactions", ["object=partnet_mobility", "object.path={tmp}", "object.root={tmp}"], ValueError,
     r"give exactly one"),
    ("collect_interactions", ["object=partnet_mobility", "object.path={tmp}/nothing"], ValueError,
     r"object\.path=.*nothing: not a PartNet-Mobility folder"),
    ("collect_interactions", ["object=partnet_mobility", "object.path={tmp}/real/1", "object.ids=[1]"], ValueError,
     r"object\.ids=\[1\]: only with object\.root"),
    ("collect_interactions", ["object=partnet_mobility", "object.root={tmp}/real", "object.source=bogus"], ValueError,
     r"object\.source='bogus'"),
    ("eval_affordance", ["checkpoint={tmp}/fake.pt", "dataset={tmp}/one", "object=partnet_mobility",
                         "object.root={tmp}/real"], ValueError, r"object=real: dataset=.*one holds other objects"),
    ("eval_affordance", ["checkpoint={tmp}/fake.pt", "dataset={tmp}/one", "object=partnet_mobility",
                         "object.root={tmp}", "object.ids=[99999]"], ValueError, r"object\.ids \(99999 under object\.root="),
    ("collect_interactions", ["num_objects=-2"], ValueError, r"InteractionJob\.num_objects=-2"),
    ("collect_interactions", ["num_objects=0", "progress=false"], ValueError, r"InteractionJob\.num_objects=0"),
    ("collect_interactions", ["pixels=0"], ValueError, r"InteractionJob\.pixels=0"),
    ("collect_interactions", ["num_shards=4", "shard=4"], ValueError, r"shard=4: must be in 0\.\.3"),
    ("train_detector", ["dataset={tmp}/empty", "train.steps=2"], ValueError, r"hold 0 frames"),
    ("train_detector", ["dataset={tmp}/missing"], ValueError, r"dataset=.*missing: no such directory .*pipeline\.render"),
    ("train_detector", ["dataset={tmp}/empty", "train.steps=0"], ValueError, r"TrainConfig\.steps=0"),
    ("train_detector", ["dataset={tmp}/empty", "train.batch_size=0"], ValueError, r"TrainConfig\.batch_size=0"),
    ("train_detector", ["dataset={tmp}/empty", "num_threads=-1"], ValueError, r"hold 0 frames|num_threads=-1"),
    ("train_affordance", ["dataset={tmp}/empty"], ValueError, r"hold 0 frames"),
    ("train_affordance", ["dataset={tmp}/missing"], ValueError, r"no such directory .*pipeline\.collect_interactions"),
    ("train_affordance", ["dataset={tmp}", "train.steps=0"], ValueError, r"AffordanceTrainConfig\.steps=0"),
    ("belief", ["detector.views=0"], ValueError, r"DetectorBeliefConfig\.views=0"),
    ("belief", ["num_objects=0"], ValueError, r"num_objects=0: must be an integer >= 1"),
    ("belief", ["detector.belief.num_particles=0"], ValueError, r"BeliefConfig\.num_particles=0"),
    ("belief", ["detector.checkpoint={tmp}/no.pt"], FileNotFoundError, r"detector\.checkpoint=.*no\.pt: no such file"),
    ("belief", ["detector.checkpoint=null"], ValueError, r"detector\.checkpoint=None"),
    ("belief", ["object=partnet_mobility", "object.path={tmp}"], ValueError, r"not a PartNet-Mobility folder"),
    ("belief", ["object=partnet_mobility", "object.root={tmp}", "object.ids=[99999]"], ValueError,
     r"object\.ids \(99999 under object\.root=.*: not a PartNet-Mobility folder"),
    ("belief", ["object=partnet_mobility", "object.root={tmp}/real", "num_objects=2", "detector.checkpoint={tmp}/fake.pt"],
     ValueError, r"num_objects=2: counts generated objects only; object=real is its 1 real object"),
    ("belief_coverage", ["num_objects=0"], ValueError, r"num_objects=0"),
    ("belief_coverage", ["compare_fractions=[2.0]", "detector.checkpoint={tmp}/fake.pt"], ValueError,
     r"geometric_fraction=2\.0 must be in \[0, 1\]"),
    ("belief_coverage", ["object=partnet_mobility", "object.root={tmp}", "object.ids=[99999]"], ValueError,
     r"object\.ids \(99999 under object\.root="),
    ("belief_coverage", ["object@real=partnet_mobility", "real.root={tmp}", "real.ids=[99999]",
                         "detector.checkpoint={tmp}/fake.pt"], ValueError, r"real\.ids \(99999 under real\.root="),
    ("belief_coverage", ["object=partnet_mobility", "object.root={tmp}/real", "object@real=partnet_mobility",
                         "real.root={tmp}/real", "detector.checkpoint={tmp}/fake.pt"], ValueError,
     r"real=real: object=real is already a real set"),
    ("eval_detector", ["checkpoint={tmp}/no.pt", "dataset={tmp}/missing"], ValueError, r"dataset=.*missing: no such"),
    ("eval_detector", ["checkpoint={tmp}/no.pt", "dataset={tmp}/empty", "real=null"], ValueError, r"hold 0 frames"),
    ("eval_detector", ["checkpoint={tmp}/no.pt", "dataset={tmp}/one", "object@real=partnet_mobility", "real.root={tmp}",
                       "real.ids=[99999]"], ValueError, r"real\.ids \(99999 under real\.root=.*real=null skips"),
    ("eval_detector", ["checkpoint={tmp}/no.pt", "dataset=[]"], ValueError, r"dataset=\[\]"),
    ("eval_affordance", ["checkpoint={tmp}/no.pt", "dataset={tmp}/missing"], ValueError,
     r"pipeline\.collect_interactions"),
    ("preview", ["dataset={tmp}/missing"], ValueError, r"no such directory"),
    # 3. plan: an empty study, a bad belief, budget, solver and particle settings
    ("plan", ["task=open_drawer", "solver=strug", "episodes=0"], ValueError, r"episodes=0: must be an integer >= 1"),
    ("plan", ["belief=foo"], FileNotFoundError, r"belief=foo: expected oracle, detector, a belief file"),
    ("plan", ["solver.num_sims=0"], ValueError, r"solver\.num_sims must be >= 1, got 0"),
    ("plan", ["solver=random", "solver.num_sims=0"], ValueError, r"random\.num_sims must be >= 1"),
    ("plan", ["solver.name=bogus"], ValueError, r"unknown solver 'bogus'; valid solvers: .*strug"),
    ("plan", ["num_particles=0"], ValueError, r"OracleConfig\.num_particles=0"),
    ("plan", ["seed=-1"], ValueError, r"seed=-1: must be an integer >= 0"),
    ("plan", ["domain.backend=physics"], ValueError, r"add motion_fit\.particles=0 to domain\.backend=physics"),
    ("plan", ["motion_fit.particles=-1"], ValueError, r"MotionFitConfig\.particles=-1 must be >= 0"),
    ("plan", ["belief=detector", "detector.checkpoint=null"], ValueError, r"belief=detector needs detector\.checkpoint"),
    ("plan", ["belief=detector", "detector.checkpoint={tmp}/no.pt"], FileNotFoundError, r"detector\.checkpoint="),
    ("plan", ["belief=detector", "detector.checkpoint={tmp}/no.pt", "detector.views=0"], ValueError,
     r"DetectorBeliefConfig\.views=0"),
    ("plan", ["affordance_checkpoint={tmp}/no.pt"], FileNotFoundError, r"affordance_checkpoint=.*no\.pt"),
    ("plan", ["domain.max_steps=0"], ValueError, r"max_steps"),
    ("run", ["planner=bogus"], ValueError, r"planner=bogus: unknown solver; valid solvers: .*strug"),
]


@pytest.mark.parametrize("stage,overrides,error,match", ROWS, ids=[f"{r[0]}:{' '.join(r[1])}" for r in ROWS])
def test_bad_setting_fails_before_any_work(tmp_path, stage, overrides, error, match):
    empty_dataset(tmp_path / "empty")
    one_frame_dataset(tmp_path / "one")
    (tmp_path / "real" / "1").mkdir(parents=True)  # a real set of one folder (only its mobility.urdf is checked)
    (tmp_path / "real" / "1" / "mobility.urdf").write_text("")
    (tmp_path / "fake.pt").write_bytes(b"")  # a checkpoint path that exists (never loaded: the row fails first)
    out = tmp_path / "out"
    out_key = "out" if stage == "preview" else "out_dir"
    overrides = [o.format(tmp=tmp_path) for o in overrides] + [f"{out_key}={out}"]
    with pytest.raises(error, match=match):
        STAGES[stage].run(compose_stage(stage, overrides))
    assert not out.exists() or not any(out.iterdir()), f"{stage} wrote {sorted(out.iterdir())} before failing"


@pytest.mark.parametrize("stage,typo", [("evaluate", "foo"), ("plan", "table1_robt"), ("run", "table1_robt")])
def test_unknown_experiment_lists_the_valid_ones(stage, typo):
    """2. ``experiment=<typo>`` used to run the defaults; now composing fails and lists conf/experiment/."""
    with pytest.raises(MissingConfigException, match=f"experiment/{typo}") as err:
        compose_stage(stage, [f"experiment={typo}"])
    assert all(name in str(err.value) for name in EXPERIMENTS)


def test_every_stage_with_experiments_refuses_typos():
    """No stage config takes ``experiment`` as optional (an optional group swallows a misspelt name)."""
    for path in (REPO / "conf").glob("*.yaml"):
        assert "optional experiment" not in path.read_text(), path.name


def test_known_experiment_still_composes():
    assert compose_stage("plan", ["experiment=table1_robot"]).episodes == 20


def test_task_typo_fails_at_compose():
    with pytest.raises(MissingConfigException, match="task/foo"):
        compose_stage("plan", ["task=foo"])


def test_collect_interactions_takes_progress():
    """4. ``progress=false`` used to be refused by the collect stage's schema."""
    assert compose_stage("collect_interactions", ["progress=false"]).progress is False


@pytest.mark.parametrize("value", [float("nan"), float("inf")])
def test_json_writers_refuse_nan(tmp_path, value):
    """3. results.json held ``"mean": NaN``; every JSON the stages write is strict now."""
    with pytest.raises(ValueError, match="JSON compliant"):
        write_json_atomic(tmp_path / "results.json", {"mean": value})
    with pytest.raises(ValueError, match="JSON compliant"):
        json_line({"discounted_return": value})
    assert not (tmp_path / "results.json").exists()


def test_failed_job_of_another_config_starts_over(tmp_path):
    """4. A job that completed no shard left a manifest that made a corrected rerun refuse."""
    from perception.dataset.shards import update_manifest

    update_manifest(tmp_path, {"views": 4, "folder": "broken"}, 1)
    (tmp_path / "objects" / "drawers_0").mkdir(parents=True)  # generated for the failed config
    manifest = update_manifest(tmp_path, {"views": 4, "folder": "fixed"}, 1)
    assert manifest["config"]["folder"] == "fixed" and not (tmp_path / "objects").exists()


def test_rerun_of_another_config_with_complete_shards_says_what_to_do(tmp_path):
    from perception.dataset.shards import update_manifest

    update_manifest(tmp_path, {"views": 4}, 1)
    (tmp_path / "shards" / "shard_00000").mkdir(parents=True)
    (tmp_path / "shards" / "shard_00000" / "summary.json").write_text(json.dumps({"frames": 1, "objects": ["a"]}))
    with pytest.raises(ValueError, match=r"differs .* 1 of its shards are complete; use another out_dir, or delete"):
        update_manifest(tmp_path, {"views": 8}, 1)


@pytest.mark.slow
@pytest.mark.parametrize("argv,message", [
    (["pipeline.render", "object=drawers", "num_objects=1", "views=0"], "RenderJob.views=0 must be an integer >= 1"),
    (["pipeline.evaluate", "experiment=foo"], "table1_toy"),
])
def test_cli_exits_nonzero_with_the_message(tmp_path, argv, message):
    proc = subprocess.run([sys.executable, "-m", *argv, f"out_dir={tmp_path / 'out'}", f"hydra.run.dir={tmp_path}"],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode != 0 and message in proc.stderr + proc.stdout
    assert not (tmp_path / "out").exists()
