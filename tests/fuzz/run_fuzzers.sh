#!/usr/bin/env bash
# Builds the fuzz targets with clang (build/fuzz) and runs each for SECONDS seconds (default
# 12: about a minute and a half for all seven) on a seed corpus of the shipped scenes, test
# files and images.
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
mkdir -p "$corpus"/{scene,obj,ply,stl,gltf,png,exr} build/fuzz/findings
cp scenes/*.json "$corpus/scene/"
cp tests/data/*.obj tests/data/mesh/*.obj "$corpus/obj/"
cp tests/data/mesh/*.ply "$corpus/ply/"
cp tests/data/mesh/*.stl "$corpus/stl/"
cp tests/data/mesh/*.gltf tests/data/mesh/*.glb "$corpus/gltf/"
cp docs/images/plate2/*.png tests/data/png/*.png "$corpus/png/"
build/fuzz/tests/fuzz/exr_seeds "$corpus/exr"
for t in scene obj ply stl gltf png exr; do
  # Inputs up to the largest seed, so that no seed is cut short (the Sierpinski room's scene
  # is over 100 KB), and at least 64 KB.
  max_len=$(find "$corpus/$t" -type f -printf '%s\n' | sort -n | tail -1)
  max_len=$(( max_len > 65536 ? max_len : 65536 ))
  # One allocation over 1 GB for an input of kilobytes is a finding too: a header believed.
  echo "fuzz_$t: ${seconds} s, inputs up to $max_len bytes"
  set +e
  build/fuzz/tests/fuzz/fuzz_$t "$corpus/$t" -max_total_time="$seconds" -timeout=10 \
    -rss_limit_mb=2048 -malloc_limit_mb=1024 -max_len="$max_len" -artifact_prefix=build/fuzz/findings/ \
    -print_final_stats=1 >"build/fuzz/$t.log" 2>&1
  status=$?
  set -e
  grep -E "stat::number_of_executed_units|ERROR|SUMMARY|Done" "build/fuzz/$t.log" || true
  # A fuzzer that fails to start, finds something or runs no input fails the script.
  if [ $status != 0 ] || ls build/fuzz/findings/ 2>/dev/null | grep -q .; then
    echo "fuzz_$t: exit status $status; see build/fuzz/$t.log and build/fuzz/findings/" >&2
    exit 1
  fi
  units=$(grep -oP 'stat::number_of_executed_units: \K[0-9]+' "build/fuzz/$t.log" || echo 0)
  if [ "${units:-0}" -lt 100 ]; then
    echo "fuzz_$t: only ${units:-0} inputs ran; see build/fuzz/$t.log" >&2
    exit 1
  fi
done
