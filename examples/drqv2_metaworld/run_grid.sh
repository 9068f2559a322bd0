#!/usr/bin/env bash
# Runs (or resumes) the comparison grid: every task × reward × seed, JOBS runs at a time, one thread each.
# A run whose summary.json exists is skipped; one with a checkpoint resumes from it. Logs go beside each run.
#   TASKS="drawer-open button-press-wall" REWARDS="rarm sparse shaped oracle rarm-ungated temporalot" \
#   SEEDS="1 2 3" JOBS=2 ENV_STEPS=200000 examples/drqv2_metaworld/run_grid.sh [build dir] [runs dir]
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
build="${1:-$root/build}"
runs="${2:-$root/runs}"
program="$build/examples/drqv2_metaworld/drqv2-metaworld"
[ -x "$program" ] || { echo "no $program: configure with -DRARM_BUILD_RL_EXAMPLES=ON and build" >&2; exit 1; }
: "${RARM_METAWORLD_ASSETS:?set RARM_METAWORLD_ASSETS to the Meta-World assets folder}"
export RARM_METAWORLD_ASSETS
# Each run computes on one thread; without this OpenBLAS would start a thread per core in every run.
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
TASKS="${TASKS:-drawer-open button-press-wall}"
REWARDS="${REWARDS:-shaped rarm sparse oracle rarm-ungated temporalot}"
SEEDS="${SEEDS:-1 2 3}"
JOBS="${JOBS:-2}"
ENV_STEPS="${ENV_STEPS:-200000}"

run_one() {  # task reward seed out
  mkdir -p "$4"
  echo "start $1 $2 seed $3" >&2
  # shellcheck disable=SC2086
  if "$program" --task "$1" --reward "$2" --seed "$3" --env-steps "$ENV_STEPS" --out "$4" ${EXTRA_ARGS:-} \
      >> "$4/run.log" 2>&1; then
    echo "done  $1 $2 seed $3" >&2
  else
    echo "FAILED $1 $2 seed $3: see $4/run.log" >&2
  fi
}
export -f run_one
export program ENV_STEPS

# Seed-major order, so that every reward has its first seed before any has its third.
for seed in $SEEDS; do
  for task in $TASKS; do
    for reward in $REWARDS; do
      out="$runs/$task/$reward/$seed"
      [ -f "$out/summary.json" ] || echo "$task $reward $seed $out"
    done
  done
done | xargs -P "$JOBS" -L 1 bash -c 'run_one "$@"' run_one
