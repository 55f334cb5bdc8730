#!/usr/bin/env bash
# The cost of streaming to Rerun: wall time of `paper_velocity` saved to an .rrd against the
# same run with no logging, whole commands (the run, the files, finishing the recording),
# medians of RUNS (default 11), run alternately. Needs a release build; BIN=path/to/wlr-studio
# measures another build (an older one, for a before-and-after).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-11}
bin=${BIN:-./target/release/wlr-studio}
tmp=$(mktemp -d)
t() { local s e; s=$(date +%s.%N); "$@" >/dev/null 2>&1; e=$(date +%s.%N); awk -v a="$s" -v b="$e" 'BEGIN { printf "%.3f\n", b - a }'; }
plain=(); rrd=()
for _ in $(seq "$runs"); do
  plain+=("$(t "$bin" run assets/scenarios/paper_velocity.toml --out "$tmp/a")")
  rrd+=("$(t "$bin" run assets/scenarios/paper_velocity.toml --out "$tmp/b" --rerun "save=$tmp/b.rrd")")
done
med() { printf '%s\n' "$@" | sort -n | sed -n "$(( ($# + 1) / 2 ))p"; }
p=$(med "${plain[@]}"); r=$(med "${rrd[@]}")
# each pair ran back to back, so a burst of load on a shared machine hits both of a pair: the
# median of the pairs' ratios is the steadier figure when the machine is contended
ratios=(); for i in "${!plain[@]}"; do ratios+=("$(awk -v p="${plain[$i]}" -v r="${rrd[$i]}" 'BEGIN { printf "%.4f", r / p }')"); done
q=$(med "${ratios[@]}")
awk -v p="$p" -v r="$r" -v q="$q" -v n="$runs" 'BEGIN { printf "no logging: %.3f s   saved to .rrd: %.3f s   extra: %.1f %% (medians of %d); median of the %d pairs: %+.1f %%\n", p, r, 100 * (r - p) / p, n, n, 100 * (q - 1) }'
rm -rf "$tmp"
