#!/usr/bin/env bash
# Every test, on a fresh Debian machine with the Rust toolchain: installs what the tests need,
# then formatting, lints and the test suite (release build: the simulation tests need speed).
set -euo pipefail
cd "$(dirname "$0")/.."

# System packages: lavapipe (software Vulkan) for the renderer and the window with no GPU,
# Xvfb for a real window with no display, python3-venv for the Rerun tooling, Chromium to
# render the report (tests/report.rs), procps (pgrep) for the Ray fault tests, a C++ compiler
# for meshoptimizer (the meshopt crate builds it: render::lod).
need_apt=()
command -v c++ >/dev/null 2>&1 || need_apt+=(g++)
ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1 || need_apt+=(mesa-vulkan-drivers libvulkan1)
command -v xvfb-run >/dev/null 2>&1 || need_apt+=(xvfb xauth)
python3 -m venv --help >/dev/null 2>&1 || need_apt+=(python3-venv)
command -v chromium >/dev/null 2>&1 || need_apt+=(chromium)
command -v pgrep >/dev/null 2>&1 || need_apt+=(procps)
if [ ${#need_apt[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need_apt[@]}"
fi

# The Rerun viewer and CLI of the SDK's version, for the recording tests.
export WLR_RERUN_VENV="${WLR_RERUN_VENV:-$HOME/.cache/wlr-studio/rerun-venv}"
if [ ! -x "$WLR_RERUN_VENV/bin/rerun" ]; then
  rm -rf "$WLR_RERUN_VENV"
  mkdir -p "$(dirname "$WLR_RERUN_VENV")"
  python3 -m venv "$WLR_RERUN_VENV"
  "$WLR_RERUN_VENV/bin/pip" install -q rerun-sdk==0.36.3
fi
"$WLR_RERUN_VENV/bin/rerun" analytics disable >/dev/null 2>&1 || true

# Ray, for the Ray backend's tests (tests/ray.rs: a local cluster on 127.0.0.1), pinned in
# python/requirements.txt.
ray_venv="${WLR_RAY_VENV:-$HOME/.cache/wlr-studio/ray-venv}"
export WLR_RAY_PYTHON="$ray_venv/bin/python"
if ! "$WLR_RAY_PYTHON" -c 'import ray' >/dev/null 2>&1; then
  rm -rf "$ray_venv"
  mkdir -p "$(dirname "$ray_venv")"
  python3 -m venv "$ray_venv"
  "$ray_venv/bin/pip" install -q -r python/requirements.txt
fi

cargo fmt --check

# Lints, API docs and the release build in one pass over the dependencies: scripts/ci-rustc.sh
# runs clippy-driver (`-D warnings`) and, for the library, rustdoc (`-D warnings`, broken links)
# on each unit of ours before compiling it with rustc: the same checks as
# `cargo clippy --release --all-targets -- -D warnings` and `RUSTDOCFLAGS="-D warnings" cargo doc
# --no-deps`, without their second, check-only compilation of every dependency (4 min 36 s of a
# cold CI on 2 cores, measured on the same tree; issue 12).
command -v clippy-driver >/dev/null 2>&1 || {
  echo "test-all.sh: clippy-driver not found; install clippy (rustup component add clippy)" >&2
  exit 1
}
export RUSTC_WORKSPACE_WRAPPER="$PWD/scripts/ci-rustc.sh"
cargo test --release --locked --all-targets --no-run
cargo test --release --locked
# The vendored rapier3d's own unit tests, the patched solver and force setter included
# (vendor/rapier3d/WLR_PATCHES.md); its doc examples are upstream's and unchanged, so not
# compiled again here.
cargo test --release --locked -p rapier3d --lib
