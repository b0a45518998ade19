#!/usr/bin/env bash
# GPU benchmark: frames per second at 1920 × 1080 for the default preset (Kerr a = 0.9,
# volumetric disk with noise, bloom, stars) and the split geodesics / disk / bloom.
#   bench/gpu.sh                 # 3 timed frames on the first adapter wgpu finds
#   bench/gpu.sh --frames 20     # more frames (a real GPU)
#   bench/gpu.sh --cpu           # also time the CPU back end on the same frame
#   bench/gpu.sh scenes/kerr-noise-fine.toml --width 1280 --height 720
# WGPU_BACKEND / WGPU_ADAPTER_NAME select the adapter. Prints a Markdown table.
set -euo pipefail
cd "$(dirname "$0")/.."
exec cargo run --release -q -p gpu --example bench -- "$@"
