#!/usr/bin/env bash
# Renders the README gallery into docs/images/ with each scene's own settings, and prints each
# render's wall time (the figures quoted in the README). Expects a built build/release.
# Plate 2's two images come from `hcrt plate2 -o docs/images/plate2` instead.
#   scripts/gallery.sh [IMAGE ...]      (default: all eight)
set -euo pipefail
cd "$(dirname "$0")/.."
hcrt=build/release/apps/hcrt
[ -x "$hcrt" ] || { echo "gallery.sh: build hcrt first (scripts/quickstart.sh)" >&2; exit 2; }
mkdir -p docs/images
# An image is NAME, rendered from scenes/NAME.json, or NAME=SCENE:SETTING, from
# scenes/SCENE.json with --set SETTING.
images=("$@")
[ ${#images[@]} -gt 0 ] || images=(default cornell-box room rock sierpinski-room
  cornell-box-radiosity=cornell-box:render.indirect=radiosity
  room-radiosity=room:render.indirect=radiosity
  default-direct=default:render.indirect=none)
for image in "${images[@]}"; do
  name=${image%%=*} scene=$name extra=()
  if [[ $image == *=* ]]; then
    spec=${image#*=}
    scene=${spec%%:*}
    extra=(--set "${spec#*:}")
  fi
  log=$("$hcrt" render "scenes/$scene.json" -o "docs/images/$name.png" "${extra[@]}" 2>&1 |
        grep -E "wall time|hemi-cubes|radiosity|irradiance")
  echo "$name: $(echo "$log" | tr -s ' ' | tr '\n' ';')"
done
