#!/usr/bin/env bash
# Instructions per hemi-cube of the rasterizer, counted by callgrind: repeatable where timings
# on these machines are not. valgrind 3.19 does not decode AVX-512, so this builds an AVX2 tree
# (build/avx2); its counts are a proxy for the native build's work.
#   bench/icount.sh [room|soup TRIANGLES N COUNT] ...   (default: the three room sizes, n = 32)
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build/avx2 -G Ninja -DHCRT_ARCH=x86-64-v3 -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/avx2 --target raster_probe >/dev/null
if [ $# -eq 0 ]; then set -- room 1000 32 100 room 10000 32 30 room 100000 32 10; fi
while [ $# -ge 4 ]; do
  kind=$1 tris=$2 n=$3 count=$4; shift 4
  base=$(HCRT_PROBE_PASSES=1 valgrind --tool=callgrind --callgrind-out-file=/dev/null build/avx2/bench/raster_probe "$kind" "$tris" "$n" 0 2>&1 | sed -n 's/.*Collected : //p')
  total=$(HCRT_PROBE_PASSES=1 valgrind --tool=callgrind --callgrind-out-file=/dev/null build/avx2/bench/raster_probe "$kind" "$tris" "$n" "$count" 2>&1 | sed -n 's/.*Collected : //p')
  echo "$kind $tris triangles, n = $n: $(( (total - base) / count )) instructions per hemi-cube"
done
