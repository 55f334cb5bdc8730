#!/usr/bin/env bash
# Every test, on a fresh Debian machine with the Rust toolchain: installs what the tests need,
# then formatting, lints and the test suite (release build: the simulation tests need speed).
set -euo pipefail
cd "$(dirname "$0")/.."

# System packages: lavapipe (software Vulkan) for the renderer and the window with no GPU,
# Xvfb for a real window with no display, python3-venv for the Rerun tooling, Chromium to
# render the report (tests/report.rs).
need_apt=()
ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1 || need_apt+=(mesa-vulkan-drivers libvulkan1)
command -v xvfb-run >/dev/null 2>&1 || need_apt+=(xvfb xauth)
python3 -m venv --help >/dev/null 2>&1 || need_apt+=(python3-venv)
command -v chromium >/dev/null 2>&1 || need_apt+=(chromium)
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

cargo fmt --check
cargo clippy --release --locked --all-targets -- -D warnings
# The API docs with their links checked: about 20 s, since rustdoc reads the dependencies'
# metadata that clippy's release check just wrote (--no-deps: our crate only).
RUSTDOCFLAGS="-D warnings" cargo doc --release --locked --no-deps
cargo test --release --locked
