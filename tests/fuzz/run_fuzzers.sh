#!/usr/bin/env bash
# Builds the fuzz targets with clang (build/fuzz) and runs each for SECONDS seconds (default
# 12: about a minute for all six) on a seed corpus of the shipped scenes, test files and images.
# A finding (crash, sanitizer report, leak, timeout) fails the script and leaves the input in
# build/fuzz/findings/.
#   tests/fuzz/run_fuzzers.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-12}
cmake -S . -B build/fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHCRT_FUZZ=ON \
  -DCMAKE_CXX_COMPILER=clang++ >/dev/null
cmake --build build/fuzz -j2
corpus=build/fuzz/corpus
rm -rf "$corpus"
mkdir -p "$corpus"/{scene,obj,ply,stl,gltf,png} build/fuzz/findings
cp scenes/*.json "$corpus/scene/"
cp tests/data/*.obj tests/data/mesh/*.obj "$corpus/obj/"
cp tests/data/mesh/*.ply "$corpus/ply/"
cp tests/data/mesh/*.stl "$corpus/stl/"
cp tests/data/mesh/*.gltf tests/data/mesh/*.glb "$corpus/gltf/"
cp docs/images/plate2/*.png tests/data/png/*.png "$corpus/png/"
for t in scene obj ply stl gltf png; do
  echo "fuzz_$t: ${seconds} s"
  build/fuzz/tests/fuzz/fuzz_$t "$corpus/$t" -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=2048 -max_len=65536 -artifact_prefix=build/fuzz/findings/ -print_final_stats=1 \
    2>&1 | grep -E "stat::number_of_executed_units|ERROR|SUMMARY|Done" || true
  if ls build/fuzz/findings/ 2>/dev/null | grep -q .; then
    echo "fuzz_$t: a finding is in build/fuzz/findings/" >&2
    exit 1
  fi
done
