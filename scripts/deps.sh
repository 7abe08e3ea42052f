#!/usr/bin/env bash
# Installs the Debian 12 packages hcrt needs, if any are missing. Uses sudo when not root.
set -euo pipefail

packages=(
  g++ cmake ninja-build
  libglm-dev libtbb-dev libopenimageio-dev doctest-dev libbenchmark-dev
  nlohmann-json3-dev libtinyobjloader-dev libcli11-dev libembree-dev
  libpolyclipping-dev pkg-config
)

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
