#!/usr/bin/env bash
# Runs every benchmark that docs/benchmarks.md quotes and keeps each one's latest output in
# docs/benchmarks/NAME.txt, headed by the date, the machine, the commit and the command, so
# that each figure there names the file (and the command) it comes from. Older outputs are in
# git's history. About 6 minutes on 2 cores; run it on an otherwise idle machine.
# usage: scripts/bench-record.sh [NAME...]   (default: all of bench render sweep mujoco
#        profile rerun window; a release build first: cargo build --release)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/wlr-studio
[ -x "$bin" ] || { echo "bench-record.sh: $bin is missing: cargo build --release first" >&2; exit 1; }
out=docs/benchmarks
mkdir -p "$out"
names=("$@")
[ ${#names[@]} -gt 0 ] || names=(bench render sweep mujoco profile rerun window)

record() { # name command...
  local name=$1
  shift
  local tmp
  tmp=$(mktemp)
  {
    echo "date: $(date -u '+%Y-%m-%d %H:%M UTC')"
    echo "machine: $(nproc) vCPUs, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(free -g | awk '/^Mem:/ { print $2 }') GiB, no GPU (lavapipe)"
    echo "commit: $(git rev-parse --short HEAD)$(git diff --quiet HEAD -- src vendor Cargo.toml Cargo.lock || echo ' (with local changes)')"
    echo "command: $*"
    echo
  } >"$tmp"
  echo "bench-record.sh: $name: $*" >&2
  "$@" >>"$tmp" 2>&1 || { cat "$tmp" >&2; rm -f "$tmp"; echo "bench-record.sh: $name failed" >&2; exit 1; }
  mv "$tmp" "$out/$name.txt"
}

for n in "${names[@]}"; do
  case "$n" in
    bench) record bench "$bin" bench --runs 7 ;;
    render) record render "$bin" bench --render ;;
    sweep) record sweep "$bin" bench --sweep --runs 9 ;;
    mujoco) record mujoco ../shared/anchors/mujoco/compare.sh "$bin" 9 ;;
    profile) record profile scripts/profile-step.sh "$bin" ;;
    rerun) record rerun scripts/bench-rerun.sh 31 ;;
    window) record window scripts/bench-window.sh 3 ;;
    *) echo "bench-record.sh: unknown benchmark $n" >&2; exit 2 ;;
  esac
done
