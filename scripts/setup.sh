#!/usr/bin/env bash
# Sets up everything this project needs on a fresh Debian bookworm machine; idempotent and fast on a rerun.
#  1. system libraries: libusb (open3d), libvulkan1 (SAPIEN)
#  2. Mesa 25 lavapipe from bookworm-backports, unpacked privately (SAPIEN refuses bookworm's Mesa 22),
#     with an ICD json that scripts/env.sh points VK_ICD_FILENAMES at
#  3. the Python virtual environment .venv with the project installed editable (+ dev and cluster extras:
#     pytest, hydra-submitit-launcher for hydra/launcher=slurm|submitit_local)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VULKAN_DIR="${STRUG_VULKAN_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/strug/lavapipe}"
MESA_VERSION="25.0.7-2~bpo12+1"
SUDO=""; [ "$(id -u)" = 0 ] || SUDO="sudo"
log() { echo "[setup] $*"; }

# --- 1. system packages -------------------------------------------------------------------------
missing=()
for pkg in libusb-1.0-0 libvulkan1 libgl1 libglib2.0-0; do
  dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  log "installing system packages: ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

# --- 2. Mesa 25 lavapipe (software Vulkan) from bookworm-backports -----------------------------------
ICD="$VULKAN_DIR/lvp_icd.json"
if [ ! -f "$ICD" ]; then
  log "fetching mesa-vulkan-drivers=$MESA_VERSION (bookworm-backports) into $VULKAN_DIR"
  apt_dir="$VULKAN_DIR/apt"
  mkdir -p "$apt_dir/lists/partial" "$apt_dir/cache/archives/partial" "$VULKAN_DIR/pkg"
  echo "deb http://deb.debian.org/debian bookworm-backports main" > "$apt_dir/sources.list"
  opts=(-o "Dir::Etc::SourceList=$apt_dir/sources.list" -o "Dir::Etc::SourceParts=/dev/null"
        -o "Dir::State::Lists=$apt_dir/lists" -o "Dir::Cache=$apt_dir/cache")
  apt-get "${opts[@]}" update -qq
  (cd "$VULKAN_DIR/pkg" && apt-get "${opts[@]}" download "mesa-vulkan-drivers=$MESA_VERSION" >/dev/null)
  dpkg-deb -x "$VULKAN_DIR"/pkg/mesa-vulkan-drivers_*.deb "$VULKAN_DIR/root"
  lib="$VULKAN_DIR/root/usr/lib/x86_64-linux-gnu/libvulkan_lvp.so"
  [ -f "$lib" ] || { echo "[setup] error: $lib missing after unpacking mesa-vulkan-drivers" >&2; exit 1; }
  python3 - "$VULKAN_DIR/root/usr/share/vulkan/icd.d/lvp_icd.x86_64.json" "$lib" "$ICD.tmp" <<'PY'
import json, sys, glob, os
src = sys.argv[1] if os.path.exists(sys.argv[1]) else glob.glob(os.path.join(os.path.dirname(sys.argv[1]), "lvp_icd*.json"))[0]
icd = json.load(open(src))
icd["ICD"]["library_path"] = sys.argv[2]
json.dump(icd, open(sys.argv[3], "w"), indent=2)
PY
  mv "$ICD.tmp" "$ICD"
  rm -rf "$apt_dir/cache"
fi

# --- 3. Python environment ----------------------------------------------------------------------
PY="${STRUG_PYTHON:-python3.11}"
command -v "$PY" >/dev/null || PY=python3
VENV="${STRUG_VENV:-$ROOT/.venv}"
[ -x "$VENV/bin/python" ] || { log "creating $VENV"; "$PY" -m venv "$VENV"; }
stamp="$VENV/.strug-installed"
want="$(cat pyproject.toml scripts/setup.sh | sha256sum | cut -d' ' -f1)"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  log "installing Python packages into $VENV (first time: several minutes)"
  "$VENV/bin/python" -m pip install -q --upgrade pip setuptools wheel
  "$VENV/bin/python" -m pip install -q -e ".[dev,cluster]"
  # One cv2/ build only: the headless one, reinstalled over the GUI build that sapien pulls in.
  cvver="$("$VENV/bin/python" -m pip show opencv-python-headless | awk '/^Version/{print $2}')"
  "$VENV/bin/python" -m pip install -q --force-reinstall --no-deps "opencv-python-headless==$cvver"
  echo "$want" > "$stamp"
fi
log "ready: VK_ICD_FILENAMES=$ICD, python=$VENV/bin/python"
