#!/usr/bin/env bash
# The test suite: installs lavapipe if no Vulkan driver is present, then runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/ensure-vulkan.sh
cargo test --release "$@"
