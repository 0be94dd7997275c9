"""Sweeps through hydra-submitit-launcher (the ``cluster`` extra, which scripts/setup.sh installs).

``hydra/launcher=submitit_local`` takes the SLURM launcher's code path on one machine: submitit pickles each
sweep point (task function, config, Hydra's singletons), starts it in a fresh ``python -m
submitit.core._submit`` process and unpickles its result. The sweeps here are the real command lines, and
their outputs must equal the same sweep through the default joblib launcher. ``hydra/launcher=slurm``
(conf/hydra/launcher/slurm.yaml) runs an evaluate sweep against stand-ins for ``sbatch``/``srun``/``sacct``
that run the generated batch script's array tasks on this machine (no SLURM cluster is reached), and the
README's cluster command lines are composed point by point and their launcher settings checked against
submitit's executors.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

REPO = Path(__file__).resolve().parents[2]
TIMINGS = {"planning_seconds", "total_planning_seconds", "sims_per_second"}
"""The only fields of an evaluate run that depend on the machine, not on the config."""
EVALUATE = ("domain=tiger", "solver=random,pomcp", "episodes=3", "solver.num_sims=20", "updater.n_particles=100",
            "progress=false")


def sweep(stage: str, sweep_dir: Path, *args: str, timeout: float = 300, path: str | None = None
          ) -> subprocess.CompletedProcess:
    """``python -m pipeline.<stage> -m <args> hydra.sweep.dir=<sweep_dir>``, checked to succeed (``path``:
    folders put in front of PATH)."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    if path:
        env["PATH"] = f"{path}{os.pathsep}{env['PATH']}"
    proc = subprocess.run([sys.executable, "-m", f"pipeline.{stage}", "-m", *args, f"hydra.sweep.dir={sweep_dir}"],
                          cwd=REPO, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc


def assert_ran_in_submitit_jobs(sweep_dir: Path, proc: subprocess.CompletedProcess, jobs: int,
                                executor: str = "local") -> None:
    """Each point ran as its own submitit job (own process, pickled result) under the sweep dir."""
    assert f"Submitit '{executor}' sweep output dir" in proc.stdout + proc.stderr
    results = sorted((sweep_dir / ".submitit").glob("*/*_result.pkl"))
    assert len(results) == jobs, results
    for pkl in results:
        out = pkl.with_name(pkl.name.replace("_result.pkl", "_log.out")).read_text()
        assert "Job completed successfully" in out, out[-2000:]


def results_by_point(sweep_dir: Path) -> dict[str, tuple[dict, list[dict]]]:
    """Sweep subdir name -> (results.json, episodes.jsonl records), machine timings left out."""
    found = {}
    for path in sweep_dir.rglob("results.json"):
        results = {k: v for k, v in json.loads(path.read_text()).items() if k not in TIMINGS}
        episodes = [{k: v for k, v in json.loads(line).items() if k not in TIMINGS}
                    for line in (path.parent / "episodes.jsonl").read_text().splitlines()]
        found[str(path.parent.relative_to(sweep_dir))] = (results, episodes)
    return found


@pytest.fixture(scope="module")
def evaluate_joblib(tmp_path_factory) -> dict[str, tuple[dict, list[dict]]]:
    """The evaluate sweep through the default launcher (joblib), the reference for the submitit runs."""
    sweep_dir = tmp_path_factory.mktemp("evaluate_joblib")
    sweep("evaluate", sweep_dir, *EVALUATE)
    found = results_by_point(sweep_dir)
    assert {r["solver"] for r, _ in found.values()} == {"random", "pomcp"}
    for results, episodes in found.values():
        assert len(results["returns"]) == len(episodes) == 3
        assert [e["discounted_return"] for e in episodes] == results["returns"]
    return found


def assert_same_results(found: dict, reference: dict) -> None:
    assert found.keys() == reference.keys()
    for point, (results, episodes) in found.items():
        assert (results, episodes) == reference[point], point  # per-episode returns, steps, sims, config, fingerprint


@pytest.mark.slow
def test_evaluate_sweep_on_submitit_local_equals_joblib(tmp_path, evaluate_joblib):
    proc = sweep("evaluate", tmp_path, *EVALUATE, "hydra/launcher=submitit_local")
    assert_ran_in_submitit_jobs(tmp_path, proc, jobs=2)
    assert_same_results(results_by_point(tmp_path), evaluate_joblib)


# Stand-ins for SLURM's commands, enough for submitit's SLURM executor: sbatch answers with a job id at once and
# then runs each array task of the batch script (with the SLURM_* variables srun would set) in the background;
# srun opens the task's --output/--error files; sacct knows no job (submitit then waits for the result files).
FAKE_SBATCH = """#!{python}
import os, re, subprocess, sys, time
script = sys.argv[-1]
first, last = map(int, re.search(r"#SBATCH --array=(\\d+)-(\\d+)", open(script).read()).groups())
job = str(4000 + os.getpid() % 1000)
if os.fork() == 0:
    os.setsid()
    null = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(null, fd)  # submitit reads sbatch's output to its end
    time.sleep(1)  # submitit names the job pickles after the id once sbatch has answered
    for task in range(first, last + 1):
        env = dict(os.environ, SLURM_JOB_ID=f"{{job}}{{task}}", SLURM_ARRAY_JOB_ID=job, SLURM_ARRAY_TASK_ID=str(task),
                   SLURM_NTASKS="1", SLURM_JOB_NUM_NODES="1", SLURM_NODEID="0", SLURM_PROCID="0",
                   SLURM_LOCALID="0", SLURM_JOB_NODELIST="localhost")
        subprocess.run(["bash", script], env=env)
    os._exit(0)
print(f"Submitted batch job {{job}}")
"""
FAKE_SRUN = """#!{python}
import os, subprocess, sys
args, files = sys.argv[1:], {{}}
while args[0].startswith("--"):
    flag = args.pop(0)
    if flag in ("--output", "--error"):
        name = args.pop(0)
        for key, value in (("%A", os.environ["SLURM_ARRAY_JOB_ID"]), ("%a", os.environ["SLURM_ARRAY_TASK_ID"]),
                           ("%t", "0")):
            name = name.replace(key, value)
        os.makedirs(os.path.dirname(name), exist_ok=True)
        files[flag] = open(name, "a")
sys.exit(subprocess.run(args, stdout=files["--output"], stderr=files["--error"]).returncode)
"""
FAKE_SACCT = "#!/bin/sh\necho 'JobID|State|NodeList'\n"


def fake_slurm(folder: Path) -> Path:
    folder.mkdir()
    for name, text in (("sbatch", FAKE_SBATCH), ("srun", FAKE_SRUN), ("sacct", FAKE_SACCT)):
        (folder / name).write_text(text.format(python=sys.executable) if name != "sacct" else text)
        (folder / name).chmod(0o755)
    return folder


@pytest.mark.slow
def test_evaluate_sweep_through_slurm_launcher_equals_joblib(tmp_path, evaluate_joblib):
    """The project's hydra/launcher=slurm end to end, sbatch to result pickles, with stand-in SLURM commands."""
    sweep_dir = tmp_path / "sweep"
    proc = sweep("evaluate", sweep_dir, *EVALUATE, "hydra/launcher=slurm", "hydra.launcher.partition=cpu",
                 path=str(fake_slurm(tmp_path / "bin")), timeout=300)
    assert_ran_in_submitit_jobs(sweep_dir, proc, jobs=2, executor="slurm")
    (script,) = sweep_dir.glob(".submitit/*/*_submission.sh")
    text = script.read_text()
    for line in ("#SBATCH --array=0-1%2", "#SBATCH --partition=cpu", "#SBATCH --time=120", "#SBATCH --mem=4GB",
                 "#SBATCH --cpus-per-task=1", "#SBATCH --job-name=evaluate"):
        assert line in text, text
    assert_same_results(results_by_point(sweep_dir), evaluate_joblib)


def render_outputs(out_dir: Path) -> dict[str, object]:
    """Every file the render stage writes under ``out_dir`` (shards, manifest, generated objects): arrays for
    ``.npz``, parsed JSON (``out_dir`` itself replaced by ``<out>``) for ``.json``, bytes otherwise.
    ``render_config.yaml`` is left out: the last shard job to finish writes its own ``shard``."""
    found: dict[str, object] = {}
    for path in sorted(p for p in out_dir.rglob("*") if p.is_file()):
        name = str(path.relative_to(out_dir))
        if name in {"render_config.yaml", ".manifest.lock"}:
            continue
        if path.suffix == ".npz":
            with np.load(path) as data:
                found[name] = {k: data[k] for k in data.files}
        elif path.suffix == ".json":
            found[name] = json.loads(path.read_text().replace(str(out_dir), "<out>"))
        else:
            found[name] = path.read_bytes()
    return found


@pytest.mark.slow
@pytest.mark.render
def test_render_shards_on_submitit_local_equal_joblib(tmp_path, renderer):
    args = ("shard=0,1", "num_shards=2", "num_objects=2", "configs=1", "views=1", "progress=false")
    sweep("render", tmp_path / "joblib", *args, f"out_dir={tmp_path / 'joblib_out'}")
    proc = sweep("render", tmp_path / "submitit", *args, f"out_dir={tmp_path / 'submitit_out'}",
                 "hydra/launcher=submitit_local")
    assert_ran_in_submitit_jobs(tmp_path / "submitit", proc, jobs=2)

    manifest = json.loads((tmp_path / "submitit_out" / "manifest.json").read_text())
    assert manifest["complete"] and manifest["frames"] == 2 and [s["index"] for s in manifest["shards"]] == [0, 1]
    joblib, submitit = render_outputs(tmp_path / "joblib_out"), render_outputs(tmp_path / "submitit_out")
    assert submitit.keys() == joblib.keys()
    assert {"manifest.json", "shards/shard_00000/frames.npz", "shards/shard_00001/annotations.json"} <= submitit.keys()
    for name, value in submitit.items():
        if isinstance(value, dict) and name.endswith(".npz"):
            assert value.keys() == joblib[name].keys(), name
            for key, array in value.items():
                other = joblib[name][key]
                assert array.dtype == other.dtype and np.array_equal(array, other), f"{name}:{key}"
        else:
            assert value == joblib[name], name


# The README's cluster command lines (without the ``python -m pipeline.<stage> -m`` in front): stage, arguments,
# number of jobs, where the sweep dir ends (None: the default, data/sweeps/<stage>/<time>).
TOY = ["experiment=table1_toy", "domain=tiger,extended_tiger,lightdark1d,lightdark2d",
       "solver=random,pomcp,pomcpow,entropy_regularized,active_learning,strug"]
ROBOT = ["experiment=table1_robot", "task=shelf,open_drawer,open_door",
         "solver=random,pomcp,pomcpow,entropy_regularized,active_learning,strug"]
RENDER = ["shard=range(0,100)", "num_shards=100", "num_objects=1500", "configs=2", "views=2",
          "out_dir=data/render/det_train"]
SLURM = ["hydra/launcher=slurm", "hydra.launcher.partition=cpu", "hydra.launcher.timeout_min=240"]
LOCAL = ["hydra/launcher=submitit_local"]
README_SWEEPS = {
    "table1_toy": ("evaluate", TOY + SLURM, 24, "sweeps/table1_toy"),
    "table1_robot": ("plan", ROBOT + SLURM, 18, "sweeps/table1_robot"),
    "render": ("render", RENDER + SLURM, 100, None),
    # One machine: submitit_local starts every point at once, so a handful of points only.
    "toy_one_machine": ("evaluate", ["experiment=table1_toy", "domain=tiger", "solver=pomcp,strug", "episodes=5",
                                     "hydra.sweep.dir=data/sweeps/try_submitit"] + LOCAL, 2, "sweeps/try_submitit"),
    "render_one_machine": ("render", ["shard=range(0,2)", "num_shards=2", "num_objects=4", "configs=1", "views=2",
                                      "out_dir=data/render/try_submitit"] + LOCAL, 2, None),
}


def sweep_points(args: list[str]) -> list[list[str]]:
    """The overrides of each job Hydra's basic sweeper makes of ``-m <args>`` (comma lists, ``range()``)."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    batches = BasicSweeper.split_arguments(OverridesParser.create().parse_overrides(args), max_batch_size=None)
    return [point for batch in batches for point in batch]


def submitit_executor(launcher: dict, tmp_path: Path, monkeypatch):
    """submitit's executor with the parameters the plugin's ``launch`` would pass it (SLURM: an ``srun`` on
    PATH is all its constructor looks for); unknown or mistyped parameters raise here as they would there."""
    import submitit
    from hydra_plugins.hydra_submitit_launcher.config import BaseQueueConf

    cluster = "slurm" if launcher["_target_"].endswith("SlurmLauncher") else "local"
    if cluster == "slurm":
        (tmp_path / "srun").write_text("#!/bin/sh\nexit 0\n")
        (tmp_path / "srun").chmod(0o755)
        monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
    params = {k: v for k, v in launcher.items() if k != "_target_"}
    init = {"folder": str(tmp_path / "submitit" / "%j")}
    if "max_num_timeout" in params:
        init[f"{cluster}_max_num_timeout"] = params.pop("max_num_timeout")
    params.pop("submitit_folder")
    base = set(OmegaConf.structured(BaseQueueConf).keys())
    executor = submitit.AutoExecutor(cluster=cluster, **init)
    executor.update_parameters(**{k if k in base else f"{cluster}_{k}": v for k, v in params.items()})
    return executor


def covering(points: list[list[str]]) -> list[list[str]]:
    """The first and last point, and enough others that each value of a short list (domain, task, solver)
    appears at least once; a long one (``range(0,100)``) is covered by its ends."""
    counts: dict[str, int] = {}
    for override in {o for point in points for o in point}:
        counts[override.split("=")[0]] = counts.get(override.split("=")[0], 0) + 1
    chosen = [points[0], points[-1]]
    for point in points:
        if any(counts[o.split("=")[0]] <= 10 and all(o not in c for c in chosen) for o in point):
            chosen.append(point)
    return chosen


@pytest.mark.parametrize("name", sorted(README_SWEEPS))
def test_readme_cluster_sweeps_compose(name, tmp_path, monkeypatch):
    """Each README cluster sweep expands to its jobs, and its points compose with the launcher's settings
    (submitit's files under the sweep dir; sbatch parameters submitit's SLURM executor accepts)."""
    import importlib

    stage, args, jobs, sweep_end = README_SWEEPS[name]
    importlib.import_module(f"pipeline.{stage}")  # registers the stage's schemas
    points = sweep_points(args)
    assert len(points) == jobs and len({tuple(p) for p in points}) == jobs
    if stage == "render":
        assert [p[0] for p in points] == [f"shard={i}" for i in range(jobs)]
    with initialize_config_dir(config_dir=str(REPO / "conf"), version_base="1.3"):
        for overrides in covering(points):
            cfg = compose(stage, overrides=overrides, return_hydra_config=True)
            launcher = OmegaConf.to_container(cfg.hydra.launcher, resolve=True)
            sweep_dir = OmegaConf.to_container(cfg.hydra.sweep, resolve=True)["dir"]
            assert launcher["submitit_folder"] == f"{sweep_dir}/.submitit/%j", "submitit's files under the sweep dir"
    if sweep_end:  # the experiment's fixed sweep dir (which pipeline.table reads), or the one given
        assert sweep_dir.endswith(sweep_end), sweep_dir
    else:  # the project's default, data/sweeps/<job name: the stage's; "app" under the compose API>/<date_time>
        assert Path(sweep_dir).parent.parent == REPO / "data" / "sweeps", sweep_dir
    if "hydra/launcher=slurm" in args:
        assert launcher["_target_"].endswith("SlurmLauncher") and launcher["partition"] == "cpu"
        assert (launcher["timeout_min"], launcher["cpus_per_task"], launcher["mem_gb"]) == (240, 1, 4)
        assert launcher["array_parallelism"] == 64
    else:
        assert launcher["_target_"].endswith("LocalLauncher")
    submitit_executor(launcher, tmp_path, monkeypatch)
