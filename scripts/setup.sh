#!/usr/bin/env bash
# Installs every Debian package primscene needs. Idempotent and non-interactive; run as root.
# Usage: scripts/setup.sh            (skips apt entirely when everything is already installed)
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config git
  libmujoco-dev                       # MuJoCo 2.2.2
  libegl-dev libegl-mesa0 libgl1-mesa-dri libopengl-dev libgl-dev  # headless EGL (Mesa llvmpipe)
  libeigen3-dev libpcl-dev libopencv-dev libassimp-dev
  libyaml-cpp-dev libcli11-dev libspdlog-dev nlohmann-json3-dev libnanoflann-dev
  libgtest-dev libgmock-dev
  python3 python3-matplotlib python3-numpy   # plots of results
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done"
