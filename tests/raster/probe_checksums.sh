#!/usr/bin/env bash
# The rasterizer's probe checksums (bench/raster_probe: every ID and depth bit of every face
# of fixed hemi-cube placements) against the values recorded here. CONTRIBUTING.md: they must
# not change unless the commit says why; when one does, record its new value here in that
# commit. The bits differ between instruction sets (the kernels' widths), so each has its
# own rows; one without rows fails, to be recorded.
#   tests/raster/probe_checksums.sh RASTER_PROBE
set -euo pipefail
probe=$1
failures=0
checked=0
isa=$(HCRT_PROBE_PASSES=1 "$probe" room 1000 32 1 | grep -oP 'checksum [0-9]+ \(\K[^)]+')
while read -r set kind triangles n count expected; do
  [ "$set" = "$isa" ] || continue
  checked=$((checked + 1))
  got=$(HCRT_PROBE_PASSES=1 "$probe" "$kind" "$triangles" "$n" "$count" |
        grep -oP 'checksum \K[0-9]+')
  if [ "$got" != "$expected" ]; then
    echo "FAIL: raster_probe $kind $triangles $n $count: checksum $got, recorded $expected" >&2
    failures=$((failures + 1))
  fi
done <<'TABLE'
AVX-512 room 1000 32 100 4528223044274265936
AVX-512 room 10000 64 20 13942463331587562747
AVX-512 soup 1000 32 100 8180782559928523540
AVX-512 soup 100000 32 5 1473946424100843609
AVX2 room 1000 32 100 16847462549398092878
AVX2 room 10000 64 20 2217364657757076387
AVX2 soup 1000 32 100 4852116690855184039
AVX2 soup 100000 32 5 18265227947747698386
TABLE
if [ $checked = 0 ]; then
  echo "FAIL: no checksums are recorded for $isa kernels: record them in $0" >&2
  exit 1
fi
[ $failures = 0 ] || exit 1
echo "raster probe: the $checked checksums of the $isa kernels as recorded"
