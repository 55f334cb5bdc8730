#!/usr/bin/env bash
# The window's frame rate and real-time factor at 1280x720 under Xvfb (no GPU: lavapipe), and
# where the frame time goes: RUNS (default 3) runs of 8 simulated seconds of the whole window,
# then of the window with the 3D view, the plots, and both left out (`gui --hide`), then of the
# window with A/B on (`gui --ab`: A = assets/presets/ab-sharp.toml beside B, the ghost drawn,
# the plots doubled, the score table shown). Each run prints its medians; the breakdown
# subtracts the medians of the runs' frame times.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
fps_of() { # the median frame rate of RUNS runs with the given extra arguments
  local all=() rtfs=()
  for _ in $(seq "$runs"); do
    local line
    line=$(WLR_STUDIO_STATE=$(mktemp) xvfb-run -a -s "-screen 0 1400x900x24" \
      ./target/release/wlr-studio gui assets/scenarios/paper_velocity.toml \
      --quit-after-s 8 --size 1280x720 --report "$@" 2>/dev/null | grep '^window:')
    echo "  ${*:-whole window}: ${line#window: }" >&2
    all+=("$(echo "$line" | awk '{print $2}')")
  done
  printf '%s\n' "${all[@]}" | sort -n | sed -n "$(( (${#all[@]} + 1) / 2 ))p"
}
ab=$(fps_of --ab assets/presets/ab-sharp.toml)
whole=$(fps_of)
no3d=$(fps_of --hide 3d)
noplots=$(fps_of --hide plots)
neither=$(fps_of --hide 3d,plots)
awk -v w="$whole" -v a="$no3d" -v p="$noplots" -v n="$neither" -v b="$ab" 'BEGIN {
  tw = 1000 / w; ta = 1000 / a; tp = 1000 / p; tn = 1000 / n
  printf "window: %.1f fps, %.1f ms a frame (median of the runs)\n", w, tw
  printf "  3D view   %5.1f ms (the frame less the frame without it)\n", tw - ta
  printf "  plots     %5.1f ms\n", tw - tp
  printf "  the rest  %5.1f ms (panels, toolbar, status, present: the frame without either)\n", tn
  printf "window with A/B on: %.1f fps, %.1f ms a frame (median of the runs; the real-time factor of each run above)\n", b, 1000 / b
}'
