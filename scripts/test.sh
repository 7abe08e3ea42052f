#!/usr/bin/env bash
# Installs what is missing, builds hcrt with its tests and benchmarks (Release, build/release)
# and runs the whole test suite. CI runs exactly this (.ci/run).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DHCRT_BUILD_TESTS=ON -DHCRT_BUILD_BENCH=ON
cmake --build build/release -j2
ctest --test-dir build/release -j2 --output-on-failure
