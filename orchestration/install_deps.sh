#!/usr/bin/env bash
# Installs the Debian packages xgdrl needs, only those that are missing.
# Used by run_tests.sh and run_local_cluster.sh; safe to run repeatedly.
# Extra package names as arguments are installed too (fuzz.sh: clang-14).
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config
  cppzmq-dev libzmq3-dev
  libprotobuf-dev protobuf-compiler
  libeigen3-dev libopencv-dev libbox2d-dev libosmesa6-dev
  libgtest-dev zlib1g-dev
  python3-numpy python3-matplotlib
  "$@"
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "[install_deps] installing: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
