#!/usr/bin/env bash
# Deterministic outputs of a wlr-studio binary, for checking that a change leaves them
# bit-identical: `scripts/golden.sh BIN DIR` writes into DIR the traces, metrics (without the
# wall-clock fields), frames, sweep CSVs and a tune's history of a fixed set of runs; compare two
# builds with `diff -r DIR_A DIR_B`. Software rendering (lavapipe) for the frames.
# usage: scripts/golden.sh BIN DIR
set -euo pipefail
bin=$(realpath "${1:?usage: golden.sh BIN DIR}")
dir=${2:?usage: golden.sh BIN DIR}
cd "$(dirname "$0")/.."
rm -rf "$dir"
mkdir -p "$dir"
dir=$(realpath "$dir")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# metrics.json without the fields that depend on the machine's speed
strip() { python3 -c 'import json,sys; m=json.load(open(sys.argv[1])); [m.pop(k,None) for k in ("wall_s","steps_per_s")]; print(json.dumps(m, indent=1))' "$1"; }

run() { # name scenario args...
  local name=$1 scenario=$2
  shift 2
  "$bin" run "$scenario" --out "$tmp/$name" "$@" > /dev/null
  mkdir -p "$dir/$name"
  cp "$tmp/$name/trace.csv" "$dir/$name/"
  strip "$tmp/$name/metrics.json" > "$dir/$name/metrics.json"
  for f in "$tmp/$name"/frame_*.png; do [ -e "$f" ] && cp "$f" "$dir/$name/"; done
  return 0
}
run velocity assets/scenarios/paper_velocity.toml --screenshot-at 0,1.5,4.5
run ice assets/scenarios/paper_ice.toml --screenshot-at 1.2
run envelope assets/scenarios/envelope.toml --set duration_s=8
run realistic assets/scenarios/paper_velocity.toml \
  --set 'sensors.profile="realistic"' --set 'motors.profile="realistic"'
run patch assets/scenarios/paper_velocity.toml \
  --set 'ground.patch=[{from_m=1.0,to_m=3.0,mu=0.15}]' --set duration_s=4
run preset assets/scenarios/paper_ice.toml --preset assets/presets/tuned.toml

"$bin" sweep assets/scenarios/paper_velocity.toml --param gains.lambda=30..120:3 \
  --param gains.boundary_layer=4..20:3 --set duration_s=3 --out "$tmp/sweep" > /dev/null 2>&1
cp "$tmp/sweep/sweep.csv" "$dir/sweep.csv"
mkdir -p "$dir/sweep_png" && cp "$tmp"/sweep/*.png "$dir/sweep_png/"
"$bin" sweep assets/scenarios/paper_velocity.toml --param gains.lambda=30..120:4 \
  --set duration_s=3 --out "$tmp/sweep_1d" > /dev/null 2>&1
cp "$tmp/sweep_1d/sweep.csv" "$dir/sweep_1d.csv"
mkdir -p "$dir/sweep_1d_png" && cp "$tmp"/sweep_1d/*.png "$dir/sweep_1d_png/"
"$bin" sweep assets/scenarios/paper_ice.toml --param ground.mu=0.1..0.5:3 --set duration_s=3 \
  --out "$tmp/sweep_mu" > /dev/null 2>&1
cp "$tmp/sweep_mu/sweep.csv" "$dir/sweep_mu.csv"
"$bin" tune assets/scenarios/paper_velocity.toml --params gains.lambda,gains.boundary_layer \
  --set duration_s=3 --budget 12 --seed 3 --out "$tmp/tune" > /dev/null 2>&1
cp "$tmp/tune/history.csv" "$tmp/tune/best.toml" "$dir/"
mkdir -p "$dir/tune_png" && cp "$tmp"/tune/*.png "$dir/tune_png/"
# the report's figures: the PNGs embedded in report.html (the HTML itself names the machine)
"$bin" report --out "$tmp/report" > /dev/null 2>&1 || true
python3 - "$tmp/report/report.html" "$dir/report_png" <<'PY'
import base64, os, re, sys
os.makedirs(sys.argv[2], exist_ok=True)
for i, b in enumerate(re.findall(r'data:image/png;base64,([A-Za-z0-9+/=]+)', open(sys.argv[1]).read())):
    open(os.path.join(sys.argv[2], f"figure_{i:02}.png"), "wb").write(base64.b64decode(b))
PY
echo "wrote $dir"
