#!/usr/bin/env bash
# Sets up everything, then runs the main job on its embedded defaults: the train-then-plan pipeline
# (python -m pipeline.run: render -> train detector -> collect interactions -> train affordance -> belief ->
# plan, CPU-sized, minutes on 2 cores; finished stages are reused on a rerun). Extra arguments go to
# pipeline.run (e.g. task=open_door planner=pomcpow, experiment=run_full); STRUG_MAIN_OUT chooses the folder.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
source scripts/env.sh
python -m pipeline.run out_dir="${STRUG_MAIN_OUT:-$ROOT/data/pipeline}" "$@"
