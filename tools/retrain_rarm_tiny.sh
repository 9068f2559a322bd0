#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Retrains the shipped default model from scratch: renders the play clips (rarm-sim play) and play clips
# with still twins (--twins), trains on them together with the shared real videos (the twins' clips as
# negatives where the objects differ: --still-twins), chooses the gate's default slack on held-out play
# clips, and copies the result to models/rarm-tiny.safetensors.
#
#   bash tools/retrain_rarm_tiny.sh [BUILD_DIR (build)] [MINUTES (85)]
#
# Needs a build with the simulation layer (rarm-sim) and $RARM_METAWORLD_ASSETS or ../shared's assets.
# Outputs go to runs/play, runs/play-twins, runs/play-heldout and runs/rarm-tiny (git-ignored). On a GPU
# machine the training uses CUDA.
set -euo pipefail
cd "$(dirname "$0")/.."
build=$(cd "${1:-build}" && pwd)  # absolute: some commands below run in tools/
minutes=${2:-85}
assets=${RARM_METAWORLD_ASSETS:-../shared/data/metaworld/assets}
videos=$(cd ../shared/data/videos && pwd)

# Play clips on scenes that no benchmark task uses (sim/src/play.cpp): seeds 7000000+ and, reaching for
# objects from the start and rendered with still twins, 7100000+ for training; 7900000+ held out for
# choosing the slack.
if [[ ! -f runs/play/manifest.json ]]; then
  "$build/sim/rarm-sim" play --assets "$assets" --out runs/play --clips 818 --frames 64 --seed 7000000 --jobs 2
fi
if [[ ! -f runs/play-twins/manifest.json ]]; then
  "$build/sim/rarm-sim" play --assets "$assets" --out runs/play-twins --clips 1000 --frames 64 --seed 7100000 \
    --jobs 2 --twins --object-share 1 --start-above-object
fi
if [[ ! -f runs/play-heldout/manifest.json ]]; then
  "$build/sim/rarm-sim" play --assets "$assets" --out runs/play-heldout --clips 40 --frames 64 --seed 7900000 --jobs 2
fi
# OpenBLAS tuning variables of this workplace slow torch down; they are dropped for these commands only.
(cd tools && env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE /usr/bin/python3 -m train.train \
  --out ../runs/rarm-tiny --minutes "$minutes" --seed 0 \
  --data "$videos:0.3" --data ../runs/play:0.2 --data ../runs/play-twins:0.5 --still-twins)
cp runs/rarm-tiny/model.safetensors models/rarm-tiny.safetensors
# The slack rule runs in the built tool (rarm choose-slack), the same for the model and the pixel baseline.
(cd tools && /usr/bin/python3 -m train.choose_slack --rarm "$build/cli/rarm" \
  --model ../models/rarm-tiny.safetensors --data ../runs/play-heldout --write)
echo "models/rarm-tiny.safetensors <- runs/rarm-tiny/model.safetensors, slack chosen on runs/play-heldout"
