# Sourced by the entry scripts: points SAPIEN at the private lavapipe unless a GPU driver is configured.
_strug_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_strug_icd="${STRUG_VULKAN_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/strug/lavapipe}/lvp_icd.json"
if [ -z "${VK_ICD_FILENAMES:-}" ] && ! command -v nvidia-smi >/dev/null 2>&1 && [ -f "$_strug_icd" ]; then
  export VK_ICD_FILENAMES="$_strug_icd"
fi
export STRUG_ASSETS="${STRUG_ASSETS:-$(cd "$_strug_root/.." && pwd)/shared/assets/partnet_mobility}"
export PATH="${STRUG_VENV:-$_strug_root/.venv}/bin:$PATH"
export MS_SKIP_ASSET_DOWNLOAD_PROMPT=1
unset _strug_root _strug_icd
