#!/usr/bin/env bash
# What the RARM reward pays the task's scripted episodes in the RL setting: each episode rendered as the loop
# renders it (one frame per agent step, 128×128 corner2) and scored by `rarm score` with the loop's session
# options (binary, --track-pace 2) against the loop's default demonstration (the scripted success on seed 900).
#   examples/drqv2_metaworld/score_scripted.sh TASK "success:1001 stall_half:2002 ..." [build dir]
set -euo pipefail
task="$1"
episodes="$2"
build="${3:-build}"
: "${RARM_METAWORLD_ASSETS:?set RARM_METAWORLD_ASSETS to the Meta-World assets folder}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

render_at_agent_rate() {  # policy seed folder
  "$build/sim/rarm-sim" render --task "$task" --policy "$1" --seed "$2" --steps 250 --out "$work/raw" \
      --format frames --assets "$RARM_METAWORLD_ASSETS" --quiet >/dev/null
  mkdir -p "$3"
  local i=0
  for frame in "$work"/raw/*.png; do  # frame 0 (the reset) and every second one after it
    if [ $((i % 2)) -eq 0 ]; then mv "$frame" "$3/"; fi
    i=$((i + 1))
  done
  rm -rf "$work/raw"
}

render_at_agent_rate success 900 "$work/reference"
echo "| $task episode | confident steps | binary reward | final progress |"
echo "|---|---|---|---|"
for episode in $episodes; do
  policy="${episode%%:*}"
  seed="${episode##*:}"
  render_at_agent_rate "$policy" "$seed" "$work/$policy-$seed"
  summary="$("$build/cli/rarm" score --reference "$work/reference" --rollout "$work/$policy-$seed" --track-pace 2 \
      --quiet | tail -n 1)"
  confident="$(sed -E 's/.*scored steps ([0-9]+) \(([0-9]+) confident\).*/\2 of \1/' <<<"$summary")"
  reward="$(sed -E 's/.*total reward ([0-9.e+-]+).*/\1/' <<<"$summary")"
  progress="$(sed -E 's/.*final progress ([0-9.e+-]+).*/\1/' <<<"$summary")"
  echo "| $policy, seed $seed | $confident | $reward | $(printf '%.2f' "$progress") |"
done
