#!/usr/bin/env bash
# Renders the README gallery into docs/images/ with each scene's own settings, and prints each
# render's wall time (the figures quoted in the README). Expects a built build/release.
#   scripts/gallery.sh [SCENE ...]      (default: all six)
set -euo pipefail
cd "$(dirname "$0")/.."
hcrt=build/release/apps/hcrt
[ -x "$hcrt" ] || { echo "gallery.sh: build hcrt first (scripts/quickstart.sh)" >&2; exit 2; }
mkdir -p docs/images
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(default cornell-box plate2-thin plate2-large room sierpinski-room)
for s in "${scenes[@]}"; do
  extra=()
  # Plate 2 f: the thin light with both jitters and adaptive supersampling (the scene file
  # itself is plate 2 a, no anti-aliasing).
  [ "$s" = plate2-thin ] && extra=(--set render.xy_jitter=true --set render.orientation_jitter=true --set render.adaptive_depth=2)
  log=$("$hcrt" render "scenes/$s.json" -o "docs/images/$s.png" "${extra[@]}" 2>&1 | grep -E "wall time|hemi-cubes")
  echo "$s: $(echo "$log" | tr -s ' ' | tr '\n' ';')"
done
