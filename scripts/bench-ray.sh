#!/usr/bin/env bash
# The Ray backend's overhead on this machine: the same sweep of 200 runs (a 20 x 10 grid of
# paper_velocity at 10 s simulated, about 0.25 s a run) with `--backend local` and with
# `--backend ray=127.0.0.1:PORT` on a cluster of this machine's cores, in alternated rounds
# (local first in odd rounds, Ray first in even ones), each whole command timed. Prints each
# round, the medians, the ratio Ray / local of the medians (the issue's goal: at most 1.25),
# the cluster's start-up (`ray start --head`, per round) and the driver's connection time, and
# checks that every Ray CSV is the local one.
# usage: scripts/bench-ray.sh [BIN] [ROUNDS]   (defaults: target/release/wlr-studio, 5)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(realpath "${1:-target/release/wlr-studio}")
rounds=${2:-5}
ray_venv="${WLR_RAY_VENV:-$HOME/.cache/wlr-studio/ray-venv}"
export WLR_RAY_PYTHON="$ray_venv/bin/python"
ray="$ray_venv/bin/ray"
[ -x "$ray" ] || { echo "no ray in $ray_venv: run scripts/test-all.sh first" >&2; exit 2; }
port=6390
tmp=$(mktemp -d)
trap '"$ray" stop --force >/dev/null 2>&1 || true; rm -rf "$tmp"' EXIT

grid=(assets/scenarios/paper_velocity.toml --param gains.lambda=30..120:20
      --param gains.boundary_layer=4..20:10 --set duration_s=10)
now() { date +%s.%N; }
elapsed() { python3 -c "print(f'{$2 - $1:.2f}')"; }
median() { python3 -c "import statistics,sys; print(f'{statistics.median(map(float, sys.argv[1:])):.2f}')" "$@"; }

local_s=(); ray_s=(); start_s=(); connect_s=()
run_local() {
  rm -rf "$tmp/local"
  local t0; t0=$(now)
  "$bin" sweep "${grid[@]}" --out "$tmp/local" >/dev/null 2>&1
  local_s+=("$(elapsed "$t0" "$(now)")")
}
run_ray() {
  rm -rf "$tmp/ray"
  local t0; t0=$(now)
  "$bin" sweep "${grid[@]}" --backend "ray=127.0.0.1:$port" --out "$tmp/ray" \
    >/dev/null 2>"$tmp/ray.err"
  ray_s+=("$(elapsed "$t0" "$(now)")")
  connect_s+=("$(grep -o '"connect_s": [0-9.]*' "$tmp/ray.err" | grep -o '[0-9.]*$')")
  cmp -s "$tmp/local/sweep.csv" "$tmp/ray/sweep.csv" || { echo "the Ray CSV differs" >&2; exit 1; }
}
for r in $(seq "$rounds"); do
  "$ray" stop --force >/dev/null 2>&1 || true
  t0=$(now)
  "$ray" start --head --node-ip-address=127.0.0.1 --port=$port --num-cpus="$(nproc)" \
    --include-dashboard=false --disable-usage-stats >/dev/null 2>&1
  start_s+=("$(elapsed "$t0" "$(now)")")
  if [ $((r % 2)) = 1 ]; then run_local; run_ray; else run_ray; run_local; fi
  echo "round $r: local ${local_s[-1]} s, ray ${ray_s[-1]} s (cluster start ${start_s[-1]} s, driver connect ${connect_s[-1]} s)"
done
ml=$(median "${local_s[@]}"); mr=$(median "${ray_s[@]}")
echo "200 runs on $(nproc) cores, $rounds rounds: median local $ml s, median ray $mr s," \
  "ratio ray/local $(python3 -c "print(f'{$mr / $ml:.3f}')")"
echo "cluster start-up (ray start --head): median $(median "${start_s[@]}") s;" \
  "driver connect: median $(median "${connect_s[@]}") s; every Ray CSV identical to the local one"
