#!/usr/bin/env bash
# The main job: build, then run both paper scenarios headless and print their summaries.
# Writes out/paper-velocity/ and out/paper-ice/ (trace.csv, metrics.json).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked
for s in paper_velocity paper_ice; do
  echo "== $s"
  ./target/release/wlr-studio run "assets/scenarios/$s.toml"
done
