#!/usr/bin/env bash
# Renders the README gallery into docs/images/ with each scene's own settings, and prints each
# render's wall time (the figures quoted in the README). Expects a built build/release.
# Plate 2's two images come from `hcrt plate2 -o docs/images/plate2` instead.
#   scripts/gallery.sh [SCENE ...]      (default: all five)
set -euo pipefail
cd "$(dirname "$0")/.."
hcrt=build/release/apps/hcrt
[ -x "$hcrt" ] || { echo "gallery.sh: build hcrt first (scripts/quickstart.sh)" >&2; exit 2; }
mkdir -p docs/images
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(default cornell-box room rock sierpinski-room)
for s in "${scenes[@]}"; do
  log=$("$hcrt" render "scenes/$s.json" -o "docs/images/$s.png" 2>&1 | grep -E "wall time|hemi-cubes")
  echo "$s: $(echo "$log" | tr -s ' ' | tr '\n' ';')"
done
