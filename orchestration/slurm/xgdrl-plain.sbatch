#!/usr/bin/env bash
# The fallback of orchestration/slurm/xgdrl.sbatch where heterogeneous jobs
# are not available: a plain job of two nodes (or more: --nodes=N), one node
# per group. The first node of the job's node list runs the servers, the
# others the actors. Same flags, same stop and resume:
#   sbatch orchestration/slurm/xgdrl-plain.sbatch --actors 8 --duration 3600
#
#SBATCH --job-name=xgdrl
#SBATCH --output=xgdrl-%j.out
#SBATCH --signal=B:TERM@120
#SBATCH --nodes=2 --ntasks-per-node=1 --exclusive
set -euo pipefail
# Slurm runs a copy of this file; the job itself is xgdrl.sbatch in the
# checkout sbatch was run from. exec keeps this shell's pid, so the signals
# Slurm sends the batch shell reach it.
ROOT="${XGDRL_ROOT:-${SLURM_SUBMIT_DIR:-$PWD}}"
exec bash "$ROOT/orchestration/slurm/xgdrl.sbatch" "$@"
