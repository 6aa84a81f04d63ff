#!/usr/bin/env bash
# Configures (Release) and builds xgdrl into build/; binaries land in build/bin/.
# Usage: orchestration/build.sh [extra cmake -D options...]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${XGDRL_BUILD_DIR:-$ROOT/build}"
JOBS="${XGDRL_JOBS:-$(nproc)}"

"$ROOT/orchestration/install_deps.sh"
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ] || [ $# -gt 0 ]; then
  cmake -S "$ROOT" -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release "$@"
fi
cmake --build "$BUILD_DIR" -j "$JOBS"
