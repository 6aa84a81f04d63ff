#!/usr/bin/env bash
# The test command: installs missing packages, configures, builds and runs
# every test with ctest. Exit status is ctest's.
# Usage: orchestration/run_tests.sh [--sanitize LIST] [ctest args, e.g. -R Track]
#   --sanitize address,undefined  builds into build-address-undefined/ with
#       ASan and UBSan and runs the unit and integration labels there;
#   --sanitize thread             TSan (build-thread/) over the tests that
#       run threads: the labels unit-concurrent and integration-concurrent.
#   Any finding fails its test. Without --sanitize: the Release build/ and
#   every test.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

SANITIZE=""
if [ "${1:-}" = "--sanitize" ]; then
  [ $# -ge 2 ] || { echo "run_tests.sh: --sanitize needs a list" >&2; exit 2; }
  SANITIZE="$2"
  shift 2
  case "$SANITIZE" in
    address | undefined | address,undefined | undefined,address | thread) ;;
    *) echo "run_tests.sh: --sanitize takes address,undefined or thread, not '$SANITIZE'" >&2
       exit 2 ;;
  esac
fi

# clang-14 for the thread-safety analysis test (tests/thread_safety).
"$ROOT/orchestration/install_deps.sh" clang-14
# slurm-wlm and munge for SlurmClusterTest, a test Slurm on this machine.
# Optional: where they cannot be installed, that test skips itself.
if [ -z "$SANITIZE" ]; then
  "$ROOT/orchestration/install_deps.sh" slurm-wlm munge ||
    echo "run_tests.sh: slurm-wlm and munge not installed; SlurmClusterTest will be skipped" >&2
fi

if [ -z "$SANITIZE" ]; then
  BUILD_DIR="${XGDRL_BUILD_DIR:-$ROOT/build}"
  XGDRL_BUILD_DIR="$BUILD_DIR" "$ROOT/orchestration/build.sh"
  cd "$BUILD_DIR"
  exec ctest --output-on-failure -j "$(nproc)" "$@"
fi

BUILD_DIR="$ROOT/build-${SANITIZE//,/-}"
XGDRL_BUILD_DIR="$BUILD_DIR" "$ROOT/orchestration/build.sh" \
  -DXGDRL_SANITIZE="$SANITIZE" -DCMAKE_BUILD_TYPE=Release
# Leaks are reported only for our own code: the suppressions name the system
# libraries (Mesa's llvmpipe, fontconfig, ...) that keep allocations until exit.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$ROOT/tests/sanitizer/lsan.supp:print_suppressions=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
export TSAN_OPTIONS="${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1:suppressions=$ROOT/tests/sanitizer/tsan.supp}"
cd "$BUILD_DIR"
# Sanitized binaries run 2-10x slower: their ctest timeouts are 4x (cmake/).
LABELS='unit|integration'
[ "$SANITIZE" = thread ] && LABELS='concurrent'
exec ctest --output-on-failure -j "$(nproc)" -L "$LABELS" "$@"
