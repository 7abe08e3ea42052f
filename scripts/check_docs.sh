#!/usr/bin/env bash
# Checks the docs (README.md, CONTRIBUTING.md, docs/*.md) as the test suite runs it:
#  - every relative link and image resolves to a file, and every #anchor to a heading of it
#    (GitHub's anchors: the heading lowercased, without punctuation but - and _, spaces as -);
#  - no commit hashes, times of day or run-diary words: docs are reports, history lives in
#    commit bodies;
#  - every render key of the loader's table (core/scene/scene_loader.cpp, kRenderKeyTable) has
#    a row in docs/scene-format.md.
# Prints one line per finding and exits 1 if there is any.
#   scripts/check_docs.sh [ROOT]
set -uo pipefail
cd "${1:-$(dirname "$0")/..}" || exit 2
docs=(README.md CONTRIBUTING.md docs/*.md)
bad=0
say() {
  echo "$*"
  bad=1
}

# The anchors of a Markdown file's headings.
anchors() {
  perl -ne 'next unless /^#+\s+(.*?)\s*$/; $h = lc $1; $h =~ s/[^a-z0-9 _-]//g; $h =~ s/ /-/g;
            print "$h\n"' "$1"
}

links=0
for doc in "${docs[@]}"; do
  dir=$(dirname "$doc")
  # Markdown links and <img src="...">, with their line numbers.
  while IFS=: read -r line target; do
    case "$target" in http://* | https://* | mailto:*) continue ;; esac
    links=$((links + 1))
    path=${target%%#*}
    anchor=""
    [[ "$target" == *"#"* ]] && anchor=${target#*#}
    file=$doc
    if [ -n "$path" ]; then
      file="$dir/$path"
      if [ ! -e "$file" ]; then
        say "$doc:$line: the link '$target' names no file ($file)"
        continue
      fi
    fi
    if [ -n "$anchor" ]; then
      if [[ "$file" != *.md ]] || ! anchors "$file" | grep -qxF -- "$anchor"; then
        say "$doc:$line: the link '$target' names no heading of $file"
      fi
    fi
  done < <(perl -ne 'while (/\]\(([^)\s]+)\)|<img src="([^"]+)"/g) { print "$.:", ($1 // $2), "\n" }' "$doc")
done

# History in the docs.
for doc in "${docs[@]}"; do
  grep -nP '(?<![0-9A-Za-z.])(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,12}(?![0-9A-Za-z]|[.-]?[0-9])' "$doc" |
    while IFS= read -r hit; do echo "$doc:${hit%%:*}: a commit hash: $(grep -oP '(?<![0-9A-Za-z.])(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,12}(?![0-9A-Za-z]|[.-]?[0-9])' <<<"${hit#*:}" | head -1)"; done
  grep -nE '\b[0-2][0-9]:[0-5][0-9]( UTC)?\b' "$doc" | sed "s|^\([0-9]*\):.*|$doc:\1: a time of day|"
  grep -niE '\b(sitting|fast phase|slow phase|this session)\b' "$doc" |
    sed "s|^\([0-9]*\):.*|$doc:\1: a run-diary word (sitting, phase, this session)|"
done > /tmp/hcrt_check_docs.$$
if [ -s /tmp/hcrt_check_docs.$$ ]; then
  cat /tmp/hcrt_check_docs.$$
  bad=1
fi
rm -f /tmp/hcrt_check_docs.$$

# Render keys against the scene format's table.
keys=$(sed -n '/^constexpr RenderKey kRenderKeyTable\[\] = {/,/^};/p' core/scene/scene_loader.cpp |
       grep -oP '^    \{"\K[a-z_]+(?=")')
[ -n "$keys" ] || say "core/scene/scene_loader.cpp: kRenderKeyTable not found"
count=0
for key in $keys; do
  count=$((count + 1))
  grep -qF "| \`$key\` |" docs/scene-format.md || say "docs/scene-format.md: the render key '$key' has no row"
done

[ "$bad" -eq 0 ] && echo "docs: $links links resolve, no history, $count render keys documented"
exit "$bad"
