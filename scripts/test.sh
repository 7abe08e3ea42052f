#!/usr/bin/env bash
# Installs what is missing, then builds and runs the whole test suite. CI runs exactly this
# (.ci/run), after removing every package scripts/deps.sh installs.
#  1. the builds users make besides the default: the rasterizer's tests with SSE2 and AVX2
#     kernels (HCRT_ARCH=x86-64, x86-64-v3), and a Debug build, whose internal checks
#     (HCRT_DCHECK) are on, of the raster and render tests;
#  2. the fuzz targets, about a minute in all (tests/fuzz/run_fuzzers.sh);
#  3. the Release build (build/release) with its tests and benchmarks and MPI required, and the
#     whole suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh --test

for arch in x86-64 x86-64-v3; do
  echo "== test_raster with HCRT_ARCH=$arch"
  cmake -S . -B "build/arch-$arch" -G Ninja -DCMAKE_BUILD_TYPE=Release -DHCRT_ARCH="$arch" \
    -DHCRT_BUILD_BENCH=OFF >/dev/null
  cmake --build "build/arch-$arch" -j2 --target test_raster
  "build/arch-$arch/tests/test_raster"
done

echo "== Debug (HCRT_DCHECK on): test_raster, test_render"
cmake -S . -B build/debug -G Ninja -DCMAKE_BUILD_TYPE=Debug -DHCRT_BUILD_BENCH=OFF >/dev/null
cmake --build build/debug -j2 --target test_raster test_render
build/debug/tests/test_raster
build/debug/tests/test_render

echo "== fuzz targets"
tests/fuzz/run_fuzzers.sh 12

echo "== Release: the whole suite"
# HCRT_MPI=ON: a machine without MPI fails here rather than leaving the MPI tests out.
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DHCRT_BUILD_TESTS=ON -DHCRT_BUILD_BENCH=ON \
  -DHCRT_MPI=ON
cmake --build build/release -j2
ctest --test-dir build/release -j2 --output-on-failure
