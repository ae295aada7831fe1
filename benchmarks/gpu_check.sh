#!/usr/bin/env bash
# The GPU check on a bare accelerator machine that cannot reach a package registry.
#
# Prepare here (with network), once, in the repository root:
#   echo /.whl/ >> .git/info/exclude
#   python3 -m pip download --only-binary=:all: --python-version 3.12 --implementation cp \
#     --platform manylinux_2_28_x86_64 --platform manylinux_2_17_x86_64 --platform manylinux2014_x86_64 \
#     -d .whl torchrl==0.15.0 tensordict==0.15.7 mujoco==4.0.1 pettingzoo==1.28.0 gymnasium==1.4.0 \
#     hydra-core==1.3.2 omegaconf antlr4-python3-runtime==4.9.3 tqdm matplotlib imageio
#   (remove the torch wheel pip adds: the machine's image brings a CUDA torch)
# then run this script there with .whl carried. Without .whl it runs on the installed environment.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -d .whl ]; then
  python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl
  export PYTHONPATH="/tmp/site:$PWD${PYTHONPATH:+:$PYTHONPATH}"
fi
export MUJOCO_GL=egl PYTHONUNBUFFERED=1
timeout 480 python3 benchmarks/gpu_check.py
