#!/usr/bin/env bash
# Sets up everything, then runs the main job on its embedded defaults. Until the robot pipeline exists
# (issue 7) the main job is Table I's toy columns (experiment=table1_toy: every solver on every toy domain,
# 1000 simulations per decision), at 20 episodes per cell, then the table. Extra arguments go to the
# evaluate sweep (e.g. episodes=100); STRUG_MAIN_OUT chooses the output folder.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
source scripts/env.sh
out="${STRUG_MAIN_OUT:-data/sweeps/main}"
python -m pipeline.evaluate -m experiment=table1_toy \
  domain=tiger,extended_tiger,lightdark1d,lightdark2d \
  solver=random,pomcp,pomcpow,entropy_regularized,active_learning,strug \
  episodes=20 hydra.sweep.dir="$out" "$@"
python -m pipeline.table "$out" --out-dir "$out"
