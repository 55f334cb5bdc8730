#!/usr/bin/env bash
# docs/results.md's boundary-layer trade-off under the realistic sensors and motors: Delta from 1
# to 100 m/s^2 (20 runs, log scale) on paper_velocity, speed error against chattering on one
# plot. Writes out/sweep-delta-realistic/ (sweep.csv, plot_*.png); with --docs, copies the
# trade-off plot docs/results.md shows to docs/sweep/.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked
out=out/sweep-delta-realistic
./target/release/wlr-studio sweep assets/scenarios/paper_velocity.toml \
  --param gains.boundary_layer=1..100:20 --log gains.boundary_layer \
  --set 'sensors.profile="realistic"' --set 'motors.profile="realistic"' \
  --maps speed_error_max_abs_mps,chatter_torque_tv_nm_per_s,chatter_wheel_hf_power,slip_speed_max_mps \
  --out "$out"
if [ "${1:-}" = --docs ]; then
  mkdir -p docs/sweep
  cp "$out/plot_trade_off.png" docs/sweep/trade_off_delta_realistic.png
fi
