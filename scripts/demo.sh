#!/usr/bin/env bash
# The main job on the bundled assets: installs lavapipe if needed, builds, runs `closeup demo`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/ensure-vulkan.sh
cargo build --release --quiet
./target/release/closeup demo -o out/demo "$@"
