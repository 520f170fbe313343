#!/usr/bin/env bash
# Installs the Debian 12 packages FBN builds and runs with. Non-interactive and idempotent:
# when every package is already installed it only checks (well under a second).
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libbullet-dev libeigen3-dev libopencv-dev libopencv-videoio-dev libosmesa6-dev
  libyaml-cpp-dev libcli11-dev libspdlog-dev nlohmann-json3-dev
  libprotobuf-dev protobuf-compiler libzmq3-dev cppzmq-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-14-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "deps: all ${#packages[@]} Debian packages present"
  exit 0
fi

echo "deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
