#!/usr/bin/env bash
# Installs the Debian 12 packages hcrt needs, if any are missing. Uses sudo when not root.
#   scripts/deps.sh          install what building and rendering need, if missing
#   scripts/deps.sh --test   also what the whole test suite needs (clang for the fuzzers)
#   scripts/deps.sh --list   print every package of both, one a line (.ci/run removes these)
set -euo pipefail

# openimageio-tools: Debian 12's libopenimageio-dev ships a CMake config whose imported
# targets name the tools' executables (iconvert, oiiotool, ...) without depending on the
# package that has them, so find_package(OpenImageIO) fails without it.
packages=(
  g++ cmake ninja-build pkg-config
  libglm-dev libtbb-dev libopenimageio-dev openimageio-tools libpng-dev libopenexr-dev
  libtiff-dev libjpeg-dev
  doctest-dev libbenchmark-dev
  nlohmann-json3-dev libtinyobjloader-dev libtinygltf-dev libcli11-dev libembree-dev
  libpolyclipping-dev libopenmpi-dev openmpi-bin
)

# The fuzz targets (tests/fuzz) are built with clang's libFuzzer.
test_packages=(clang libclang-rt-14-dev)

case "${1:-}" in
  --list)
    printf '%s\n' "${packages[@]}" "${test_packages[@]}"
    exit 0
    ;;
  --test) packages+=("${test_packages[@]}") ;;
  "") ;;
  *) echo "usage: scripts/deps.sh [--test | --list]" >&2; exit 2 ;;
esac

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

sudo=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "hcrt: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo=(sudo)
fi
echo "hcrt: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
