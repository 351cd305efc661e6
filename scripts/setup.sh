#!/usr/bin/env bash
# Create (or reuse) ./.venv and install vmpc with everything it needs, from nothing but Python and apt.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${VENV:-.venv}
PYTHON=${PYTHON:-python3}

# Offscreen rendering (MUJOCO_GL=egl) needs Mesa's EGL and GL drivers; torch.compile's CPU backend (the
# compiled planning steps) needs a C++ compiler and the Python headers, the eager planner's one-pass
# compositing (vmpc_predictors/native.py) the C compiler that comes with it.
missing=()
for pkg in libegl1 libegl-mesa0 libgl1-mesa-dri libgles2 g++; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
if [ ${#missing[@]} -gt 0 ]; then
    echo "installing system packages: ${missing[*]}"
    $SUDO apt-get update -qq && $SUDO apt-get install -y -qq "${missing[@]}"
fi
# The headers of this very Python (an interpreter apt does not manage has its own; if they cannot be
# installed, planning still works: torch.compile then warns once and the predictor runs eager).
include=$("$PYTHON" -c "import sysconfig; print(sysconfig.get_paths()['include'])")
if [ ! -f "$include/Python.h" ]; then
    headers=$("$PYTHON" -c "import sys; print(f'python{sys.version_info[0]}.{sys.version_info[1]}-dev')")
    echo "installing $headers (Python.h, for torch.compile)"
    { $SUDO apt-get update -qq && $SUDO apt-get install -y -qq "$headers"; } \
        || echo "warning: could not install $headers; compiled planning will fall back to eager"
fi

[ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV"
PIP="$VENV/bin/python -m pip"
# Without a GPU, take the CPU build of torch: plain `pip install torch` pulls ~3 GB of CUDA wheels.
if ! "$VENV/bin/python" -c "import torch" 2>/dev/null; then
    if command -v nvidia-smi >/dev/null 2>&1 && nvidia-smi >/dev/null 2>&1; then
        $PIP install -q "torch>=2.4"
    else
        $PIP install -q "torch==2.13.0+cpu" || $PIP install -q "torch==2.13.0"
    fi
fi
$PIP install -q -e ".[dev]" -e plugins/vmpc-example
# The eager planner's one-pass compositing, built now (about a second) rather than in the first plan
"$VENV/bin/python" -c "from vmpc_predictors import native; native.library()"
echo "vmpc installed in $VENV"
