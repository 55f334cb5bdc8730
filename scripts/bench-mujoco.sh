#!/usr/bin/env bash
# The simulation's steps per second against MuJoCo's on the same robot, run alternately in one
# invocation: ROUNDS rounds (default 5) of `wlr-studio bench --runs 3` (the simulation and the
# controller of `paper_velocity`, ideal sensors) and `../shared/anchors/mujoco/run.sh 3` (raw
# mj_step, 1 ms, no controller), then the medians of the rounds and their ratio.
# BASELINE=path/to/an/older/wlr-studio adds that binary to each round, for before and after.
# RUNS=N gives each of ours N runs of `bench` instead of 3 (25 is about as many steps as the
# anchor's 3 x 60,000, so that both average over as many seconds of a machine whose speed
# changes from one second to the next).
# MUJOCO_ANCHOR overrides the anchor's path. Needs a release build.
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-5}
bin=./target/release/wlr-studio
anchor=${MUJOCO_ANCHOR:-../shared/anchors/mujoco/run.sh}
baseline=${BASELINE:-}
if [ ! -x "$bin" ]; then
  echo "bench-mujoco: $bin is missing: run cargo build --release first" >&2; exit 1
fi
if [ ! -x "$anchor" ]; then
  echo "bench-mujoco: the MuJoCo anchor $anchor is missing (set MUJOCO_ANCHOR)" >&2; exit 1
fi
if [ -n "$baseline" ] && [ ! -x "$baseline" ]; then
  echo "bench-mujoco: BASELINE=$baseline is not an executable" >&2; exit 1
fi
ours() { "$1" bench --runs "${2:-3}" --json | python3 -c 'import json, sys; print(round(json.load(sys.stdin)["steps_per_s"]))'; }
med() { printf '%s\n' "$@" | sort -n | sed -n "$(( ($# + 1) / 2 ))p"; }
mj=(); us=(); base=()
for r in $(seq "$rounds"); do
  us+=("$(ours "$bin" "${RUNS:-3}")")
  mj+=("$("$anchor" 3 | awk '{ print $2 }')")
  line="round $r: wlr-studio ${us[-1]}  MuJoCo ${mj[-1]}"
  if [ -n "$baseline" ]; then
    base+=("$(ours "$baseline" "${RUNS:-3}")")
    line="$line  baseline ${base[-1]}"
  fi
  echo "$line steps/s"
done
u=$(med "${us[@]}"); m=$(med "${mj[@]}")
awk -v u="$u" -v m="$m" -v n="$rounds" 'BEGIN { printf "wlr-studio %d steps/s   MuJoCo %d steps/s   ratio %.2f   (medians of %d rounds)\n", u, m, u / m, n }'
# The fastest round of each: what each program does on the machine's fast seconds, which a
# median of a machine that switches between a fast and a slow speed does not show.
best() { printf '%s\n' "$@" | sort -n | tail -1; }
awk -v u="$(best "${us[@]}")" -v m="$(best "${mj[@]}")" 'BEGIN { printf "wlr-studio %d steps/s   MuJoCo %d steps/s   ratio %.2f   (the fastest round of each)\n", u, m, u / m }'
if [ -n "$baseline" ]; then
  b=$(med "${base[@]}")
  awk -v b="$b" -v m="$m" -v u="$u" 'BEGIN { printf "baseline   %d steps/s   ratio to MuJoCo %.2f   wlr-studio / baseline %.2f\n", b, b / m, u / b }'
fi
