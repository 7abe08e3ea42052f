#!/usr/bin/env bash
# hcrt's interreflection against Cycles on one scene (docs/experiments.md, "Bounced light
# against a path tracer"): renders, with Blender's Cycles, a reference at 4096 samples, the
# same at 1024 samples with another seed (the reference's own noise) and direct light alone,
# and with hcrt the radiosity render at the scene's defaults and direct light alone (both
# linear: render.clip = 0); prints each against the reference, per pixel and over 4 x 4 and
# 8 x 8 blocks, with whole-process times, and writes hcrt | Cycles | 4 x |difference| as one
# PNG. Skipped (exit 0) when Blender is not installed.
#   bench/cycles/against_cycles.sh SCENE WxH OUT_FOLDER
set -euo pipefail
cd "$(dirname "$0")/../.."
command -v blender >/dev/null || { echo "against_cycles.sh: no blender; skipped"; exit 0; }
scene=$1 res=$2 out=$3
hcrt=build/release/apps/hcrt
mkdir -p "$out"
cycles() {  # NAME SAMPLES SEED [BOUNCES]
  local t0=$SECONDS
  blender -b --factory-startup -P bench/cycles/render_scene.py -- "$scene" "$out/$1.exr" \
    --resolution "$res" --samples "$2" --seed "$3" ${4:+--bounces $4} >/dev/null 2>&1
  echo "$1: $((SECONDS - t0)) s"
}
timed_hcrt() {  # NAME SETTINGS...
  local name=$1; shift
  /usr/bin/time -f "$name: %e s" "$hcrt" render "$scene" -q --resolution "$res" \
    --set render.clip=0 "$@" -o "$out/$name.exr"
}
cycles cycles-4096 4096 3
cycles cycles-1024 1024 5
cycles cycles-direct 1024 5 0
timed_hcrt hcrt-radiosity --set render.indirect=radiosity
timed_hcrt hcrt-direct
for a in cycles-1024 hcrt-radiosity hcrt-direct; do
  for block in 1 4 8; do
    echo -n "$a, blocks of $block: "
    blender -b --factory-startup -P bench/cycles/compare.py -- "$out/$a.exr" \
      "$out/cycles-4096.exr" "$block" 2>/dev/null | grep "^compare:"
  done
done
for block in 1 4 8; do
  echo -n "hcrt-direct against cycles-direct, blocks of $block: "
  blender -b --factory-startup -P bench/cycles/compare.py -- "$out/hcrt-direct.exr" \
    "$out/cycles-direct.exr" "$block" 2>/dev/null | grep "^compare:"
done
# The picture: display-encoded images and the difference, scaled 4 times, side by side.
oiiotool "$out/hcrt-radiosity.exr" --ch R,G,B "$out/cycles-4096.exr" --ch R,G,B --sub --abs \
  --mulc 4 -o "$out/difference.exr"
oiiotool "$out/hcrt-radiosity.exr" --ch R,G,B "$out/cycles-4096.exr" --ch R,G,B \
  "$out/difference.exr" --mosaic 3x1 --colorconvert linear sRGB -d uint8 -o "$out/side-by-side.png"
echo "wrote $out/side-by-side.png"
