#!/usr/bin/env bash
# Runs every libFuzzer target in fuzz/ (one per decoder of peer or file
# input) for --seconds N each, under ASan and UBSan, and prints the
# executions per target and in total. Exit status 1 if any target crashed,
# leaked, hung or ran out of memory; the input that did it is kept in
# fuzz/crashes/<target>/ (replay it: build-fuzz/bin/<target>_fuzz FILE).
#
# Usage: orchestration/fuzz.sh [--seconds N] [--only TARGET] [--merge]
#   --seconds N   fuzzing time per target (default 60)
#   --only T      one target (e.g. wire_envelope)
#   --merge       afterwards, merge what the fuzzers found into the committed
#                 corpus fuzz/corpus/<target>/ (minimised: only inputs that
#                 add coverage), which the normal test suite replays
#                 (FuzzCorpus.* tests). Large: 30 s per target adds about
#                 3,000 files (14 MB); commit a finding's input, not all.
# Build: clang-14 in build-fuzz/ (XGDRL_FUZZ=ON, no tests); the growing
# working corpus lives in build-fuzz/corpus/<target>/.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${XGDRL_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}"
EACH=60 ONLY="" MERGE=0
usage() { sed -n '2,18p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) EACH="${2:-}"; shift 2 ;;
    --only) ONLY="${2:-}"; shift 2 ;;
    --merge) MERGE=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "fuzz.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
[[ "$EACH" =~ ^[1-9][0-9]*$ ]] || { echo "fuzz.sh: --seconds needs a positive integer" >&2; exit 2; }

TARGETS=()
for f in "$ROOT"/fuzz/*_fuzz.cc; do
  t="$(basename "$f" _fuzz.cc)"
  [ -z "$ONLY" ] || [ "$t" = "$ONLY" ] && TARGETS+=("$t")
done
[ ${#TARGETS[@]} -gt 0 ] || { echo "fuzz.sh: no target named $ONLY" >&2; exit 2; }

"$ROOT/orchestration/install_deps.sh" clang-14 libclang-rt-14-dev
mkdir -p "$BUILD"
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DXGDRL_FUZZ=ON -DXGDRL_BUILD_TESTS=OFF \
  -DXGDRL_NATIVE=OFF > "$BUILD/configure.log" 2>&1 ||
  { cat "$BUILD/configure.log" >&2; exit 1; }
cmake --build "$BUILD" -j "$(nproc)" --target "${TARGETS[@]/%/_fuzz}"

# Every target reads its input from memory but for the file decoders, which
# get a scratch file in TMPDIR (fuzz/fuzz_util.h).
SCRATCH="$(mktemp -d /tmp/xgdrl-fuzz.XXXXXX)"
trap 'rm -rf "$SCRATCH"' EXIT
printf "%-20s %12s %10s %8s  %s\n" target executions "exec/s" corpus result
TOTAL=0 FAILED=0
for t in "${TARGETS[@]}"; do
  work="$BUILD/corpus/$t" crashes="$ROOT/fuzz/crashes/$t"
  mkdir -p "$work" "$crashes"
  log="$BUILD/fuzz-$t.log"
  rc=0
  TMPDIR="$SCRATCH" timeout $((EACH + 120)) "$BUILD/bin/${t}_fuzz" \
    -max_total_time="$EACH" -print_final_stats=1 -timeout=10 \
    -rss_limit_mb=2048 -malloc_limit_mb=1024 -max_len=65536 \
    -artifact_prefix="$crashes/" "$work" "$ROOT/fuzz/corpus/$t" \
    > "$log" 2>&1 || rc=$?
  execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)"
  rate="$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)"
  size="$(find "$work" -type f | wc -l)"
  result=ok
  if [ "$rc" -ne 0 ]; then
    result="FAILED (exit $rc, log $log)"
    FAILED=1
  fi
  rmdir "$crashes" 2>/dev/null || true  # kept only when it holds a finding
  TOTAL=$((TOTAL + ${execs:-0}))
  printf "%-20s %12s %10s %8s  %s\n" "$t" "${execs:-?}" "${rate:-?}" "$size" "$result"
  if [ "$MERGE" -eq 1 ]; then
    TMPDIR="$SCRATCH" "$BUILD/bin/${t}_fuzz" -merge=1 -max_len=65536 \
      "$ROOT/fuzz/corpus/$t" "$work" >> "$log" 2>&1
  fi
done
echo "total executions: $TOTAL in ${#TARGETS[@]} targets x ${EACH} s"
exit "$FAILED"
