#!/usr/bin/env bash
# Paper-style figures (Figs. 4-8) and a markdown summary with our numbers
# next to Portugal et al. 2022's, from one or more xgdrl run directories
# (episodes.csv, resources.csv, eval/ from xgdrl-eval when present).
# With --solve, the solve-run report instead (report/make_solve_report.py):
# return and lap-finish rate against env frames and wall time next to the
# paper preset, validation.csv, losses.csv and solve_summary.md.
#
# Usage: orchestration/report.sh [--solve] [--out DIR] RUN_DIR [RUN_DIR ...]
#   --solve     write the solve_*.png figures and solve_summary.md
#   --out DIR   where the figures and summary go (default: RUN_DIR/report
#               for one run, else the first run's parent dir + /report)
# Needs python3 with numpy and matplotlib (Debian python3-numpy,
# python3-matplotlib; orchestration/install_deps.sh installs them).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

usage() { sed -n '2,14p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
OUT=""
SCRIPT=make_report.py
DIRS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) OUT="${2:-}"; [ -n "$OUT" ] || { echo "report.sh: --out needs a directory" >&2; exit 2; }; shift 2 ;;
    --solve) SCRIPT=make_solve_report.py; shift ;;
    -h|--help) usage; exit 0 ;;
    --*) echo "report.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) DIRS+=("$1"); shift ;;
  esac
done
[ ${#DIRS[@]} -gt 0 ] || { usage >&2; exit 2; }
if [ -z "$OUT" ]; then
  if [ ${#DIRS[@]} -eq 1 ]; then OUT="${DIRS[0]%/}/report"
  else OUT="$(dirname "${DIRS[0]%/}")/report"; fi
fi

# The first interpreter that has both modules (a pyenv/venv python3 on PATH
# may lack Debian's packages, which live under /usr/bin/python3).
PY=""
for candidate in "${XGDRL_PYTHON:-}" python3 /usr/bin/python3; do
  [ -n "$candidate" ] || continue
  if "$candidate" -c 'import numpy, matplotlib' 2>/dev/null; then PY="$candidate"; break; fi
done
[ -n "$PY" ] || { echo "report.sh: no python3 with numpy and matplotlib (apt-get install python3-numpy python3-matplotlib)" >&2; exit 2; }
exec "$PY" "$ROOT/orchestration/report/$SCRIPT" --out "$OUT" "${DIRS[@]}"
