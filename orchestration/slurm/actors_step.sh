#!/usr/bin/env bash
# One task of the actors' job step (orchestration/slurm/xgdrl.sbatch starts
# one per actor node with srun): this node's share of the job's actors, run
# and supervised by orchestration/run_actors.sh.
#
# Usage: actors_step.sh --run-dir DIR --actors N
#   Task T of S (SLURM_PROCID, SLURM_NTASKS) runs ids first..first+count-1,
#   N split as evenly as it goes, the first N % S tasks one more.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
die() { echo "actors_step.sh: $*" >&2; exit 2; }
RUN_DIR="" ACTORS=""
while [ $# -gt 0 ]; do
  case "$1" in
    --run-dir) RUN_DIR="${2:-}"; shift 2 ;;
    --actors) ACTORS="${2:-}"; shift 2 ;;
    *) die "unknown argument '$1'" ;;
  esac
done
[ -n "$RUN_DIR" ] || die "--run-dir DIR is required"
[[ "$ACTORS" =~ ^[1-9][0-9]*$ ]] || die "--actors needs a positive integer"
TASK="${SLURM_PROCID:?not in a Slurm step}" TASKS="${SLURM_NTASKS:?not in a Slurm step}"
PER=$((ACTORS / TASKS)) EXTRA=$((ACTORS % TASKS))
COUNT=$((PER + (TASK < EXTRA ? 1 : 0)))
FIRST=$((TASK * PER + (TASK < EXTRA ? TASK : EXTRA)))
if [ "$COUNT" = 0 ]; then
  echo "actors_step.sh: more actor nodes than actors; none on $(hostname)"
  exit 0
fi
# The run directory is created by the batch shell on another node: a shared
# file system may show it here a moment later.
for _ in $(seq 100); do [ -d "$RUN_DIR" ] && break; sleep 0.1; done
[ -d "$RUN_DIR" ] || die "no $RUN_DIR on $(hostname): the run directory must be on a shared path"
exec "$ROOT/orchestration/run_actors.sh" --no-build --run-dir "$RUN_DIR" \
  --count "$COUNT" --first-id "$FIRST"
