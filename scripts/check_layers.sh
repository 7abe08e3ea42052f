#!/usr/bin/env bash
# Checks the layering rule of CONTRIBUTING.md: every `#include "..."` of the project's own
# headers points at the file's own folder or at a folder below it. Prints one line per
# include that points up or sideways, and exits 1 if there is any; the test suite runs it.
#   scripts/check_layers.sh [ROOT]
set -euo pipefail
cd "${1:-$(dirname "$0")/..}"

# Folder -> the folders its files may include, besides its own. A folder not named here
# (bench/, tests/) may include everything.
declare -A may=(
  [core]=""
  [core/mesh]="core"
  [core/image]="core"
  [core/scene]="core core/mesh"
  [raster]="raster/detail core core/mesh core/image core/scene"
  [raster/detail]="raster core core/mesh core/image core/scene"
  [render/direct]="raster raster/detail core core/mesh core/image core/scene"
  [render/indirect]="render/direct raster raster/detail core core/mesh core/image core/scene"
  [render/output]="core core/mesh core/image core/scene"
  [render]="render/direct render/indirect render/output raster raster/detail core core/mesh core/image core/scene"
  [render/distributed]="render render/direct render/indirect render/output raster raster/detail core core/mesh core/image core/scene"
  [apps]="render/distributed render render/direct render/indirect render/output raster raster/detail core core/mesh core/image core/scene"
)

bad=0
checked=0
while IFS= read -r file; do
  folder=$(dirname "$file")
  [ -n "${may[$folder]+x}" ] || continue
  allowed=" $folder ${may[$folder]} "
  while IFS= read -r line; do
    header=$(sed -E 's/^#include "([^"]+)".*/\1/' <<<"${line#*:}")
    where=$(dirname "$header")
    [ "$where" = "." ] && continue  # a file beside it, named without its folder
    checked=$((checked + 1))
    if [[ "$allowed" != *" $where "* ]]; then
      echo "$file:${line%%:*}: includes $header, but $folder may include only: ${may[$folder]:-nothing outside itself}"
      bad=1
    fi
  done < <(grep -n -E '^#include "' "$file" || true)
done < <(git ls-files -- '*.h' '*.cpp' 2>/dev/null || find . -name '*.h' -o -name '*.cpp' | sed 's|^\./||')

# Each layer folder must be in the table, so that a new folder is not left unchecked.
for folder in $(git ls-files -- 'core/*' 'raster/*' 'render/*' 'apps/*' 'core/*.h' 2>/dev/null |
                grep -E '\.(h|cpp)$' | xargs -n1 dirname | sort -u); do
  if [ -z "${may[$folder]+x}" ]; then
    echo "$folder: not in scripts/check_layers.sh's table of what each folder may include"
    bad=1
  fi
done

[ "$bad" -eq 0 ] && echo "layers: $checked includes of project headers, none pointing up a layer"
exit "$bad"
