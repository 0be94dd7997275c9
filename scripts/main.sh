#!/usr/bin/env bash
# Sets up everything, then runs the main job on its embedded defaults. Until the robot pipeline exists
# (issue 7) the main job is Table I's toy columns: every solver on every toy domain, then the table.
# Extra arguments are passed to the evaluate sweep (e.g. episodes=100).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
source scripts/env.sh
out="data/sweeps/main"
python -m pipeline.evaluate -m \
  domain=tiger,extended_tiger,lightdark1d,lightdark2d \
  solver=random,pomcp,pomcpow,entropy_regularized,active_learning,strug \
  episodes=20 progress=false hydra.sweep.dir="$out" "$@"
python -m pipeline.table "$out" --out-dir "$out"
