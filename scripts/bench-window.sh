#!/usr/bin/env bash
# The window's frame rate and real-time factor at 1280x720 under Xvfb (no GPU: lavapipe), and
# where the frame time goes: RUNS (default 3) runs of 8 simulated seconds of the whole window,
# then of the window with the 3D view, the plots, and both left out (`gui --hide`), then of the
# window with A/B on (`gui --ab`: A = assets/presets/ab-sharp.toml beside B, the ghost drawn,
# the plots doubled, the score table shown; interleaved with the whole window's runs), then of the window while a tune runs in the
# background (`gui --tune`: the tune panel's default, lambda and Delta, 60 evaluations, each run
# in a fresh folder; the window runs until the tune has finished or 90 simulated seconds), then
# of the window on wren, the second robot, drawn with its meshes: as shipped (40,596 triangles)
# and made with four times the detail (scripts/make-wren.py --detail 2.3: 205,932 triangles, the
# issue's 200k; its scenario from `init`), the latter also at the file's full detail
# (`gui --full-detail`: no levels of detail, render::lod). The whole window, A/B on, and the
# three wren lines (wren, wren at 200k with and without levels of detail) run interleaved, one
# run of each in turn, so that a machine slowing down weighs on all alike.
# Each run prints its medians; the breakdown subtracts the medians of the runs' frame times.
# BENCH=meshes runs only the paper robot and the three wren lines, interleaved.
# BASELINE=BINARY adds the paper robot and A/B on drawn by another build of wlr-studio (one run
# of each in the same rounds, in turn with this build's) and the ratios of the medians.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
one_run() { # the frame rate of one run with the given extra arguments; its line on stderr
  local line
  line=$(WLR_STUDIO_STATE=$(mktemp) xvfb-run -a -s "-screen 0 1400x900x24" \
    "${BIN:-./target/release/wlr-studio}" gui "${SCENARIO:-assets/scenarios/paper_velocity.toml}" \
    --quit-after-s 8 --size 1280x720 --report "$@" 2>/dev/null | grep '^window:')
  echo "  ${LABEL:-${*:-whole window}}: ${line#window: }" >&2
  echo "$line" | awk '{print $2}'
}
median() { # of the numbers given
  printf '%s\n' "$@" | sort -n | sed -n "$(( ($# + 1) / 2 ))p"
}
fps_of() { # the median frame rate of RUNS runs with the given extra arguments
  local all=()
  for _ in $(seq "$runs"); do
    all+=("$(one_run "$@")")
  done
  median "${all[@]}"
}
tune_of() { # the median frame rate during a tune of RUNS runs; each run's tune line on stderr
  local all=()
  for _ in $(seq "$runs"); do
    local out line dir
    dir=$(mktemp -d)
    out=$(WLR_STUDIO_STATE=$(mktemp) xvfb-run -a -s "-screen 0 1400x900x24" \
      ./target/release/wlr-studio gui assets/scenarios/paper_velocity.toml \
      --quit-after-s 90 --quit-after-tune --size 1280x720 --report \
      --tune gains.lambda,gains.boundary_layer --tune-budget 60 --tune-out "$dir" 2>/dev/null)
    rm -rf "$dir"
    line=$(echo "$out" | grep '^tune:')
    echo "  with a tune: ${line#tune: }" >&2
    all+=("$(echo "$line" | sed -E 's/.*meanwhile ([0-9.]+) fps.*/\1/')")
  done
  printf '%s\n' "${all[@]}" | sort -n | sed -n "$(( (${#all[@]} + 1) / 2 ))p"
}
heavy=$(mktemp -d)
trap 'rm -rf "$heavy"' EXIT
python3 scripts/make-wren.py --detail 2.3 --out "$heavy/wren_description" >&2
./target/release/wlr-studio init "$heavy/wren_description/urdf/wren.urdf" --out "$heavy/wren.toml" >/dev/null
paper=() with_ab=() wren=() heavy_lod=() heavy_full=() base_paper=() base_ab=()
for _ in $(seq "$runs"); do
  paper+=("$(LABEL="paper robot" one_run)")
  if [ "${BENCH:-}" != meshes ]; then
    with_ab+=("$(LABEL="paper robot, A/B on" one_run --ab assets/presets/ab-sharp.toml)")
  fi
  if [ -n "${BASELINE:-}" ]; then
    base_paper+=("$(BIN=$BASELINE LABEL="baseline: paper robot" one_run)")
    base_ab+=("$(BIN=$BASELINE LABEL="baseline: paper robot, A/B on" one_run --ab assets/presets/ab-sharp.toml)")
  fi
  wren+=("$(LABEL="wren" SCENARIO=assets/scenarios/wren.toml one_run)")
  heavy_lod+=("$(LABEL="wren at 200k" SCENARIO=$heavy/wren.toml one_run)")
  heavy_full+=("$(LABEL="wren at 200k, --full-detail" SCENARIO=$heavy/wren.toml one_run --full-detail)")
done
whole=$(median "${paper[@]}")
mesh_lines() {
  awk -v p="$whole" -v w="$(median "${wren[@]}")" -v h="$(median "${heavy_lod[@]}")" \
    -v f="$(median "${heavy_full[@]}")" 'BEGIN {
    printf "window on the paper robot (no meshes): %.1f fps, %.1f ms a frame (median of the runs)\n", p, 1000 / p
    printf "window on wren (40,596 triangles): %.1f fps, %.1f ms a frame (median of the runs)\n", w, 1000 / w
    printf "window on wren at 205,932 triangles: %.1f fps, %.1f ms a frame (median of the runs), %.2f of the paper robot'"'"'s rate\n", h, 1000 / h, h / p
    printf "  the same at full detail (--full-detail): %.1f fps, %.1f ms a frame: levels of detail draw it %.2f times as fast\n", f, 1000 / f, h / f
  }'
}
baseline_lines() {
  [ -n "${BASELINE:-}" ] || return 0
  awk -v p="$whole" -v a="$(median "${with_ab[@]:-0}")" -v bp="$(median "${base_paper[@]}")" \
    -v ba="$(median "${base_ab[@]}")" -v bin="$BASELINE" 'BEGIN {
    printf "baseline %s, in the same rounds: the paper robot %.1f fps, this build %.1f (%.2fx)\n", bin, bp, p, p / bp
    if (a > 0) printf "  A/B on: baseline %.1f fps, this build %.1f (%.2fx)\n", ba, a, a / ba
  }'
}
if [ "${BENCH:-}" = meshes ]; then
  mesh_lines
  baseline_lines
  exit 0
fi
tune=$(tune_of)
ab=$(median "${with_ab[@]}")
no3d=$(fps_of --hide 3d)
noplots=$(fps_of --hide plots)
neither=$(fps_of --hide 3d,plots)
awk -v w="$whole" -v a="$no3d" -v p="$noplots" -v n="$neither" -v b="$ab" -v t="$tune" 'BEGIN {
  tw = 1000 / w; ta = 1000 / a; tp = 1000 / p; tn = 1000 / n
  printf "window: %.1f fps, %.1f ms a frame (median of the runs)\n", w, tw
  printf "  3D view   %5.1f ms (the frame less the frame without it)\n", tw - ta
  printf "  plots     %5.1f ms\n", tw - tp
  printf "  the rest  %5.1f ms (panels, toolbar, status, present: the frame without either)\n", tn
  printf "window with A/B on: %.1f fps, %.1f ms a frame (median of the runs, run in turn with the whole window'"'"'s: %.2f of its rate; the real-time factor of each run above)\n", b, 1000 / b, b / w
  printf "window during a tune: %.1f fps, %.1f ms a frame (median of the runs; each tune and its real-time factor above)\n", t, 1000 / t
}'
mesh_lines
baseline_lines
