#!/usr/bin/env bash
# Runs every libFuzzer harness of a fuzz build for SECONDS each (default 60) on its seed corpora; what a
# run adds to a corpus stays under BUILD/fuzz-corpus, never in the repository. Exits non-zero at the first
# harness that finds a crash, leak or hang (its input is saved as BUILD/fuzz-artifacts/<harness>-crash-*).
#   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
#     -DRARM_BUILD_FUZZ=ON -DRARM_SANITIZE=ON -DRARM_BUILD_BENCH=OFF -DRARM_BUILD_CLI=OFF \
#     -DRARM_BUILD_PYTHON=OFF -DRARM_BUILD_SIM=OFF
#   cmake --build build-fuzz --target fuzz_safetensors fuzz_config fuzz_manifest fuzz_image_folder
#   tests/fuzz/run.sh build-fuzz 600
set -euo pipefail
build=${1:?usage: run.sh BUILD_DIR [SECONDS_EACH]}
seconds=${2:-60}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$build/fuzz-artifacts"

for name in safetensors config manifest image_folder; do
  seeds=("$here/corpus/$name")
  [ "$name" = safetensors ] && seeds+=("$here/../data/malformed")
  scratch="$build/fuzz-corpus/$name"
  mkdir -p "$scratch"
  echo "== fuzz_$name: ${seconds} s"
  log="$build/fuzz-artifacts/$name.log"
  status=0
  "$build/tests/fuzz/fuzz_$name" "$scratch" "${seeds[@]}" -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$build/fuzz-artifacts/$name-" >"$log" 2>&1 ||
    status=$?
  grep -E '^(#[0-9]+ +DONE|stat::number_of_executed_units|stat::peak_rss_mb)' "$log" || true
  if [ "$status" -ne 0 ]; then
    tail -n 40 "$log" >&2
    echo "fuzz_$name failed (exit $status): its input is in $build/fuzz-artifacts" >&2
    exit 1
  fi
done
