#!/usr/bin/env bash
# Installs what is missing, builds hcrt (Release, build/release) and renders the default scene
# to out/default.png.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DHCRT_BUILD_TESTS=OFF -DHCRT_BUILD_BENCH=OFF
cmake --build build/release -j2 --target hcrt
mkdir -p out
build/release/apps/hcrt render scenes/default.json -o out/default.png
echo "Open out/default.png"
