#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The training call of a GPU loan (docs/gpu-training.md). Run on the lent machine, in the repository, after
# every part of the training pack was unpacked into DATADIR: trains the shipped recipe on CUDA for MINUTES,
# with the sampling spread over the machine's cores, and copies what should come back into OUTDIR (the tool's
# $OUT): the model, its initial weights, the loss log and curve, the settings and the training log.
#
#   bash tools/train_on_gpu.sh DATADIR MINUTES OUTDIR [more train.train options, e.g. --seed 1]
#
# python3 is the machine's own (the lent machines' holds CUDA PyTorch); a rehearsal here names another with
# PYTHON=/usr/bin/python3.
#
# The optimiser checkpoint stays behind: it is larger than a file that comes back may be.
set -euo pipefail
data=$(cd "$1" && pwd)
minutes=$2
out=$(mkdir -p "$3" && cd "$3" && pwd)
shift 3
python=${PYTHON:-python3}
cd "$(dirname "$0")"
# A rehearsal on a CPU machine (RARM_REHEARSE=1, with a minute or two) checks the whole call before a loan.
if [[ "${RARM_REHEARSE:-0}" != 1 ]]; then
  "$python" -c 'import torch, sys; sys.exit(0 if torch.cuda.is_available() else "no CUDA device: not a GPU machine")'
fi
"$python" pack_training_data.py check "$data"  # a machine given back between calls lost the earlier parts
run=/tmp/rarm-gpu-run
workers=$(( $(nproc) > 4 ? $(nproc) - 2 : 1 ))
# Each worker hands its batches (about 47 MB, four ahead) over through /dev/shm, which may be small there.
shm_kib=$(df -k --output=avail /dev/shm | tail -1)
if (( shm_kib < workers * 4 * 64 * 1024 )); then
  mount -o remount,size=$(( workers * 4 * 64 + 1024 ))M /dev/shm || echo "/dev/shm: only $shm_kib KiB free" >&2
fi
# The progress bar redraws one line; the log keeps every 200th state of it and every other line.
PYTHONUNBUFFERED=1 "$python" -m train.train --out "$run" --minutes "$minutes" --workers "$workers" \
  --data "$data/videos:0.3" --data "$data/play:0.2" --data "$data/play-twins:0.5" --still-twins "$@" \
  2>&1 | tr '\r' '\n' | awk '!/^[0-9]+step / || NR % 200 == 0' | tee "$out/train.log"
for name in model.safetensors untrained.safetensors loss.csv loss.png config.json; do
  if [[ -f "$run/$name" ]]; then cp "$run/$name" "$out/"; fi  # no initial weights after --init
done
