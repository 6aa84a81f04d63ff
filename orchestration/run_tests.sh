#!/usr/bin/env bash
# The test command: installs missing packages, configures, builds and runs
# every test with ctest. Exit status is ctest's.
# Usage: orchestration/run_tests.sh [ctest args, e.g. -R Track]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${XGDRL_BUILD_DIR:-$ROOT/build}"

"$ROOT/orchestration/build.sh"
cd "$BUILD_DIR"
ctest --output-on-failure -j "$(nproc)" "$@"
