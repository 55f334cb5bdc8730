#!/usr/bin/env bash
# CI's compiler for our own crate (cargo's RUSTC_WORKSPACE_WRAPPER; scripts/test-all.sh sets it):
# clippy's lints and the API docs' checks come out of the release build itself, so that the
# dependencies are compiled once, not also type-checked a second time for `cargo clippy` and
# `cargo doc` (4 min 36 s of a cold CI on 2 cores, measured on the same tree; issue 12, item 5).
#
# For each unit of ours (the library, its unit tests, the binary, each integration test) cargo
# runs `ci-rustc.sh RUSTC ARGS...`, and this script
#   1. lints it: clippy-driver with the same arguments, emitting metadata only into a scratch
#      folder, with `-D warnings` (what `cargo clippy --release --all-targets -- -D warnings`
#      checks: the same units, the same cfgs);
#   2. for the library, checks its API docs: rustdoc with the same crate, cfgs and dependency
#      paths, `-D warnings` (what `RUSTDOCFLAGS="-D warnings" cargo doc --no-deps` checks),
#      written to target/doc;
#   3. compiles it with the real rustc and the arguments untouched, so the binaries CI tests
#      are the ones `cargo build --release` makes. clippy-driver's own output would differ: it
#      turns MIR optimisations off for its lints.
# A lint or a doc warning fails the unit, and with it the build, before step 3.
set -euo pipefail

rustc="$1"
shift

# cargo's queries of the compiler (`-vV`, `--print ...`), and anything that names no crate,
# go straight to rustc.
is_unit=false
for a in "$@"; do
  case "$a" in
    -vV | --print | --print=*) exec "$rustc" "$@" ;;
    --crate-name) is_unit=true ;;
  esac
done
$is_unit || exec "$rustc" "$@"
# Only wlr-studio's own units: the vendored rapier3d is a workspace member (so that CI runs its
# tests) but keeps upstream's code, lints and docs as they are.
[ "${CARGO_PKG_NAME:-wlr-studio}" = wlr-studio ] || exec "$rustc" "$@"

orig_args=("$@")

# clippy-driver and rustdoc of the toolchain that cargo's rustc belongs to (CLIPPY_DRIVER and
# RUSTDOC, where set, name others).
toolchain_bin="$(dirname "$(command -v "$rustc")")"
tool() {
  if [ -x "$toolchain_bin/$1" ]; then echo "$toolchain_bin/$1"; else echo "$1"; fi
}
clippy_driver="${CLIPPY_DRIVER:-$(tool clippy-driver)}"
rustdoc="${RUSTDOC:-$(tool rustdoc)}"
lint_args=() doc_args=()
is_lib=false is_test=false out_dir=
while [ $# -gt 0 ]; do
  a="$1"
  shift
  case "$a" in
    --emit=*) lint_args+=(--emit=metadata) ;;
    --out-dir)
      out_dir="$1"
      shift
      lint_args+=(--out-dir "$out_dir/../clippy-lint")
      ;;
    --json=*)
      # Diagnostics as JSON for cargo to render, but no artifact notices: the metadata written
      # here is not the unit's, and cargo must not start a dependent unit on it.
      json=",${a#--json=},"
      json="${json//,artifacts,/,}"
      json="${json#,}"
      [ -n "${json%,}" ] && lint_args+=("--json=${json%,}")
      doc_args+=("$a")
      ;;
    --test)
      is_test=true
      lint_args+=("$a")
      ;;
    --crate-type)
      [ "$1" = lib ] && is_lib=true
      lint_args+=("$a" "$1")
      doc_args+=("$a" "$1")
      shift
      ;;
    # Arguments with a value that rustdoc takes as rustc does.
    --crate-name | --cfg | --check-cfg | -L | --extern | --cap-lints | -W | -A | -D | --error-format)
      lint_args+=("$a" "$1")
      doc_args+=("$a" "$1")
      shift
      ;;
    # Codegen options: the lint pass keeps them (same cfgs), rustdoc needs none of them.
    -C)
      lint_args+=("$a" "$1")
      shift
      ;;
    -C*) lint_args+=("$a") ;;
    *)
      lint_args+=("$a")
      doc_args+=("$a")
      ;;
  esac
done

"$clippy_driver" "${lint_args[@]}" -D warnings

if $is_lib && ! $is_test && [ -n "$out_dir" ]; then
  "$rustdoc" "${doc_args[@]}" -o "$out_dir/../../doc" -D warnings
fi

exec "$rustc" "${orig_args[@]}"
