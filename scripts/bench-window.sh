#!/usr/bin/env bash
# The window's frame rate and real-time factor at 1280x720 under Xvfb (no GPU: lavapipe):
# RUNS (default 3) runs of 8 simulated seconds, each printing its medians.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
for _ in $(seq "$runs"); do
  WLR_STUDIO_STATE=$(mktemp) xvfb-run -a -s "-screen 0 1400x900x24" \
    ./target/release/wlr-studio gui assets/scenarios/paper_velocity.toml \
    --quit-after-s 8 --size 1280x720 --report 2>/dev/null | grep '^window:'
done
