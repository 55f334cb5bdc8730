#!/usr/bin/env bash
# docs/results.md's lambda x Delta map of paper_velocity: 12 x 12 runs, both axes in log scale,
# on every core. Writes out/sweep-lambda-delta/ (sweep.csv, map_<metric>.png); with --docs,
# copies the two maps docs/results.md shows to docs/sweep/.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked
out=out/sweep-lambda-delta
./target/release/wlr-studio sweep assets/scenarios/paper_velocity.toml \
  --param gains.lambda=10..300:12 --param gains.boundary_layer=0.5..60:12 \
  --log gains.lambda --log gains.boundary_layer \
  --maps speed_error_max_abs_mps,chatter_torque_tv_nm_per_s,s_outside_boundary_frac,slip_speed_max_mps \
  --out "$out"
if [ "${1:-}" = --docs ]; then
  mkdir -p docs/sweep
  cp "$out/map_speed_error_max_abs_mps.png" "$out/map_chatter_torque_tv_nm_per_s.png" docs/sweep/
fi
