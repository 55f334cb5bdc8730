#!/usr/bin/env bash
# Every test, on a fresh Debian machine with the Rust toolchain: installs what the tests need,
# then formatting, lints and the test suite (release build: the simulation tests need speed).
set -euo pipefail
cd "$(dirname "$0")/.."

# System packages the tests need: lavapipe (software Vulkan) for the renderer's screenshot
# tests on a machine with no GPU.
need_apt=()
ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1 || need_apt+=(mesa-vulkan-drivers libvulkan1)
if [ ${#need_apt[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need_apt[@]}"
fi

cargo fmt --check
cargo clippy --release --locked --all-targets -- -D warnings
cargo test --release --locked
