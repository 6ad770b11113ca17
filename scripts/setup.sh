#!/usr/bin/env bash
# Fresh-machine setup: system packages for headless rendering, a venv in .venv, the CPU build of
# torch, and eqv_planner itself (editable, with the test extra). Safe to run again.
#   scripts/setup.sh          what the main job needs
#   scripts/setup.sh --test   also Debian's chromium (the browser check of the Meshcat HTML export)
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(libegl1 libegl-mesa0 libgl1-mesa-dri)  # Drake RenderEngineVtk through EGL + Mesa (headless)
for arg in "$@"; do
  case "$arg" in
    --test) packages+=(chromium) ;;
    *) echo "setup: unknown option $arg (allowed: --test)" >&2; exit 2 ;;
  esac
done
missing=()
for pkg in "${packages[@]}"; do
  # "install ok installed" only: a removed package keeps its config files and passes `dpkg -s`
  [[ $(dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null) == "install ok installed" ]] || missing+=("$pkg")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=""; [[ $(id -u) -ne 0 ]] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq && $sudo_cmd apt-get install -y -qq "${missing[@]}"
fi

python_bin=${PYTHON:-python3.11}
command -v "$python_bin" >/dev/null || python_bin=python3
[[ -x .venv/bin/python ]] || "$python_bin" -m venv .venv
pip=(.venv/bin/python -m pip -q --disable-pip-version-check)

# torch: always the CPU build. A plain `torch` requirement on Linux pulls a multi-GB CUDA
# build, so install the +cpu wheel first (local wheel cache, else PyTorch's CPU index); the
# project's `torch==2.13.0` is then already satisfied.
if ! .venv/bin/python -c "import torch" 2>/dev/null; then
  "${pip[@]}" install "torch==2.13.0+cpu" 2>/dev/null \
    || "${pip[@]}" install "torch==2.13.0+cpu" --index-url https://download.pytorch.org/whl/cpu
fi
"${pip[@]}" install -e ".[test]"
echo "setup: ok ($(.venv/bin/python -c 'import importlib.metadata as m; print("torch", m.version("torch"), "drake", m.version("drake"))'))"
