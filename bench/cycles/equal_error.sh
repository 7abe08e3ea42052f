#!/usr/bin/env bash
# hcrt's bounced light (the irradiance cache, and a full gather at every point) and Cycles at
# 32 to 1024 samples, each against Cycles at 4096 samples (docs/experiments.md, "Bounced light
# with the irradiance cache"): per pixel over interior pixels (hcrt compare --interior, the
# polygons from hcrt's AOVs), per pixel over every pixel that is not a light, and over 4 x 4
# blocks (bench/cycles/compare.py), with each render's CPU seconds (user + system, whole
# process). Skipped (exit 0) when Blender is not installed.
#   bench/cycles/equal_error.sh SCENE WxH OUT_FOLDER
set -euo pipefail
cd "$(dirname "$0")/../.."
command -v blender >/dev/null || { echo "equal_error.sh: no blender; skipped"; exit 0; }
scene=$1 res=$2 out=$3
hcrt=build/release/apps/hcrt
mkdir -p "$out"
cpu() {  # NAME COMMAND...: runs it, prints NAME and its CPU seconds
  local name=$1; shift
  /usr/bin/time -f "%U %S" -o "$out/$name.time" "$@" >/dev/null 2>&1
  awk -v n="$name" '{printf "%s %.2f\n", n, $1 + $2}' "$out/$name.time" >&2
}
cycles() {  # NAME SAMPLES SEED
  cpu "$1" blender -b --factory-startup -P bench/cycles/render_scene.py -- "$scene" \
    "$out/$1.exr" --resolution "$res" --samples "$2" --seed "$3"
}
[ -f "$out/reference.exr" ] || cycles reference 4096 3 >/dev/null
for m in cache:true full:false; do
  cpu "hcrt-${m%%:*}" "$hcrt" render "$scene" -q --resolution "$res" --threads 2 \
    --set render.clip=0 --set render.indirect=radiosity --set "render.irradiance_cache=${m#*:}" \
    --aov -o "$out/hcrt-${m%%:*}.exr"
done
for spp in 32 64 128 256 512 1024; do cycles "cycles-$spp" "$spp" 7; done
# Every image as R, G, B (for compare.py) and with hcrt's polygon IDs (for --interior).
oiiotool "$out/hcrt-cache.exr" --ch polygonID -o "$out/ids.exr"
echo "| image | CPU s | interior pixels | all pixels | 4 x 4 blocks |"
echo "|---|---|---|---|---|"
for image in hcrt-cache hcrt-full cycles-32 cycles-64 cycles-128 cycles-256 cycles-512 cycles-1024; do
  oiiotool "$out/$image.exr" --ch R,G,B -o "$out/$image-rgb.exr"
  oiiotool "$out/$image-rgb.exr" "$out/ids.exr" --chappend -o "$out/$image-ids.exr"
  interior=$("$hcrt" compare "$out/$image-ids.exr" "$out/reference.exr" --interior --csv |
             tail -1 | awk -F, '{printf "%.2f%%", 100 * $1 / $9}')
  blocks() {
    blender -b --factory-startup -P bench/cycles/compare.py -- "$out/$image-rgb.exr" \
      "$out/reference.exr" "$1" 2>/dev/null | grep -o '[0-9.]*% of the mean' | cut -d' ' -f1
  }
  seconds=$(awk '{printf "%.2f", $1 + $2}' "$out/$image.time")
  echo "| $image | $seconds | $interior | $(blocks 1) | $(blocks 4) |"
done
