#!/usr/bin/env bash
# Fresh-machine setup: system packages for headless rendering, a venv in .venv, torch (the CPU
# build, or the CUDA build where an NVIDIA GPU is present), and eqv_planner itself (editable, with
# the test extra). Safe to run again.
#   scripts/setup.sh          what the main job needs
#   scripts/setup.sh --test   also Debian's chromium (the browser check of the Meshcat HTML export)
#   scripts/setup.sh --cuda   the CUDA build of torch even where no GPU is seen; --cpu: a venv
#                             without torch gets the CPU build even beside a GPU. EQV_TORCH_CUDA
#                             names PyTorch's CUDA wheel index (default cu128)
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(libegl1 libegl-mesa0 libgl1-mesa-dri)  # Drake RenderEngineVtk through EGL + Mesa (headless)
build=auto
for arg in "$@"; do
  case "$arg" in
    --test) packages+=(chromium) ;;
    --cuda) build=cuda ;;
    --cpu) build=cpu ;;
    *) echo "setup: unknown option $arg (allowed: --test, --cuda, --cpu)" >&2; exit 2 ;;
  esac
done
if [[ $build == auto ]]; then
  build=cpu
  nvidia-smi -L 2>/dev/null | grep -q '^GPU ' && build=cuda  # the driver sees a GPU
fi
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

# torch before the package: the project's `torch==2.13.0` is then already satisfied. Without a GPU
# the CPU build (the local wheel cache, else PyTorch's CPU index): a plain `torch` requirement on
# Linux would pull a multi-GB CUDA build. With one, the CUDA build from PyTorch's index, replacing
# a CPU build a venv made earlier holds (training picks the GPU by itself: training/loop.py).
has_cuda_torch='import sys, torch; sys.exit(torch.version.cuda is None)'
if [[ $build == cuda ]]; then
  if ! .venv/bin/python -c "$has_cuda_torch" 2>/dev/null; then
    .venv/bin/python -c "import torch" 2>/dev/null && "${pip[@]}" uninstall -y torch
    "${pip[@]}" install "torch==2.13.0" --index-url "https://download.pytorch.org/whl/${EQV_TORCH_CUDA:-cu128}"
  fi
elif ! .venv/bin/python -c "import torch" 2>/dev/null; then
  "${pip[@]}" install "torch==2.13.0+cpu" 2>/dev/null \
    || "${pip[@]}" install "torch==2.13.0+cpu" --index-url https://download.pytorch.org/whl/cpu
fi
"${pip[@]}" install -e ".[test]"
echo "setup: ok ($(.venv/bin/python -c 'import importlib.metadata as m; print("torch", m.version("torch"), "drake", m.version("drake"))'))"
