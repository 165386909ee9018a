#!/usr/bin/env bash
# Installs the Debian packages fdof needs, only those missing. Quiet when all are present.
set -euo pipefail
packages=(build-essential cmake pkg-config git python3
  libglfw3-dev libimgui-dev libembree-dev libglm-dev libopenexr-dev libtbb-dev
  libgtest-dev libbenchmark-dev libtinygltf-dev libtinyobjloader-dev nlohmann-json3-dev libstb-dev
  openexr xvfb xauth mesa-utils xdotool imagemagick gnuplot-nox libgl1-mesa-dri
  clang libclang-rt-14-dev)
missing=()
for p in "${packages[@]}"; do
  [ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)" = "install ok installed" ] || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "fdof: installing missing Debian packages: ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "fdof: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
