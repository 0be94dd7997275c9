#!/usr/bin/env bash
# Sets up everything, then runs the whole test suite (what CI runs). Extra arguments go to pytest.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
bash scripts/setup.sh
source scripts/env.sh
python -m pytest -q "$@"
