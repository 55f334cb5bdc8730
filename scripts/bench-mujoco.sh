#!/usr/bin/env bash
# compare.sh with a before-and-after: ROUNDS rounds (default 9) of `wlr-studio bench --runs 3`
# (its steps_per_s: the free-running loop of `paper_velocity` with the controller, ideal
# sensors) and the fair MuJoCo peer's `run.sh 3` (../shared/anchors/mujoco: the same robot,
# upright under a small balancing controller, driving the same profile), alternated, then the
# medians over the rounds and the ratio of the medians (never the fastest round).
# BASELINE=path/to/an/older/wlr-studio adds that binary to each round, for a before and after.
# MUJOCO_ANCHOR overrides the peer's run.sh. Needs a release build.
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-9}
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
ours() { "$1" bench --runs 3 --json | python3 -c 'import json, sys; print(round(json.loads(sys.stdin.read().splitlines()[-1])["steps_per_s"]))'; }
med() { printf '%s\n' "$@" | sort -n | sed -n "$(( ($# + 1) / 2 ))p"; }
mj=(); us=(); base=()
for r in $(seq "$rounds"); do
  us+=("$(ours "$bin")")
  mj+=("$("$anchor" 3 | awk '{ print $2 }')")
  line="round $r: wlr-studio ${us[-1]}  MuJoCo ${mj[-1]}"
  if [ -n "$baseline" ]; then
    base+=("$(ours "$baseline")")
    line="$line  baseline ${base[-1]}"
  fi
  echo "$line steps/s"
done
u=$(med "${us[@]}"); m=$(med "${mj[@]}")
awk -v u="$u" -v m="$m" -v n="$rounds" 'BEGIN { printf "wlr-studio %d steps/s   MuJoCo %d steps/s   ratio of the medians %.2f   (%d rounds)\n", u, m, u / m, n }'
if [ -n "$baseline" ]; then
  b=$(med "${base[@]}")
  awk -v b="$b" -v m="$m" -v u="$u" 'BEGIN { printf "baseline   %d steps/s   ratio to MuJoCo %.2f   wlr-studio / baseline %.2f\n", b, b / m, u / b }'
fi
