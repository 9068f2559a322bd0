#!/usr/bin/env bash
# The first thing to run on a fresh Debian 12 machine: installs the packages the library and the rarm tool
# need, builds them in build-demo/, and rewards the bundled demonstration's success and failure rollouts
# (data/demo) with the shipped model, printing what each earns and drawing demo.png.
set -euo pipefail
cd "$(dirname "$0")/.."

SUDO=$([ "$(id -u)" = 0 ] && echo "" || echo sudo)
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get install -y -qq --no-install-recommends \
  build-essential cmake libeigen3-dev libopencv-dev nlohmann-json3-dev >/dev/null

cmake -S . -B build-demo -DCMAKE_BUILD_TYPE=Release -DRARM_BUILD_TESTS=OFF -DRARM_BUILD_BENCH=OFF \
  -DRARM_BUILD_PYTHON=OFF -DRARM_BUILD_SIM=OFF >/dev/null
cmake --build build-demo -j "$(nproc)" --target rarm_cli >/dev/null
build-demo/cli/rarm demo --plot demo.png --quiet
