#!/usr/bin/env bash
# The Slurm launcher (orchestration/slurm/xgdrl.sbatch) on a real Slurm:
# orchestration/slurm/local_slurm.sh brings up munged, a slurmctld and two
# slurmd (nodes n1 and n2) on this machine. A heterogeneous job: the servers
# on n1, two actors on n2 through srun, CURVE on (the launcher always
# secures). Checks:
#   1. a 60 s job trains (episodes logged, learner updates) and its
#      explainer answers this script, the "submit host", through
#      orchestration/slurm/explain.sh;
#   2. scancel stops it cleanly: every process exits on SIGTERM well before
#      KillWait, the learner and the replay write their checkpoints, the
#      accounting balances, no process is left, and nothing is lost: Slurm
#      signals every process at once, the replay too, and the replay drains
#      (ReplayService::Drain) the chunks the actors flush on their SIGTERM;
#   3. a second job on the same run directory resumes from the checkpoints
#      (the learner's step, the episode count), trains on and ends by its
#      own --duration, again with nothing left: the servers ask the actors
#      to stop first (RUN_DIR/actors.stop) and wait for them, so that end
#      loses no transition;
#   4. the fallback, a plain two-node job (orchestration/slurm/
#      xgdrl-plain.sbatch), runs the servers on the first node and the actors
#      on the second, resumes, and ends as cleanly, losing nothing either;
#   5. SIGTERM to the batch shell alone (scancel --batch, as the time limit
#      signals it) stops the actors' step, then the servers, with
#      checkpoints and nothing lost;
#   6. Slurm is torn down (also on failure): its daemons gone, temp dirs
#      removed. Bounded: about 1.5 minutes, at most 5 minutes on failures.
#
# Usage: tests/integration/slurm_cluster_test.sh BUILD_DIR. Exit 77 (ctest:
# skipped) without root, or where slurm-wlm and munge are missing and cannot
# be installed (orchestration/install_deps.sh slurm-wlm munge).
set -euo pipefail
BUILD_DIR="$(cd "${1:?usage: slurm_cluster_test.sh BUILD_DIR}" && pwd)"
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$ROOT"  # sbatch's submit directory is the checkout
export XGDRL_BUILD_DIR="$BUILD_DIR"
skip() { echo "SKIPPED: $*"; exit 77; }
fail() { echo "FAILED: $*"; exit 1; }
[ "$(id -u)" = 0 ] || skip "the test Slurm's daemons and jobs run as root"
have_slurm() {
  local b
  for b in munged mungekey slurmctld slurmd sbatch srun squeue scancel scontrol sinfo; do
    command -v "$b" > /dev/null || return 1
  done
}
if ! have_slurm; then
  echo "slurm_cluster_test.sh: installing slurm-wlm and munge"
  orchestration/install_deps.sh slurm-wlm munge > /dev/null 2>&1 ||
    skip "slurm-wlm and munge are not installed and apt-get could not install them"
  have_slurm || skip "slurm-wlm and munge installed, but their commands are missing"
fi
for b in xgdrl-replay xgdrl-learner xgdrl-actor xgdrl-explainer xgdrl-explain xgdrl-keygen xgdrl-accounting; do
  [ -x "$BUILD_DIR/bin/$b" ] || fail "no $BUILD_DIR/bin/$b"
done

KILL_WAIT=60  # SIGTERM to SIGKILL at a cancel: a clean stop takes far less
WORK="$(mktemp -d /tmp/xgdrl-slurm.XXXXXX)"
SLURM_DIR="$WORK/slurm" RUN_DIR="$WORK/run"
export SLURM_CONF="$SLURM_DIR/slurm.conf"
DAEMONS=""  # the Slurm and munge daemons' pids, read at `up`

# left_behind: pids of processes whose command line names the run dir (the
# xgdrl processes, run_local_cluster.sh, run_actors.sh); no forks, so that
# no helper of this scan is one of them.
left_behind() {
  local f args
  for f in /proc/[0-9]*/cmdline; do
    mapfile -d '' args 2> /dev/null < "$f" || continue
    [[ "${args[*]:-}" == *"$RUN_DIR"* ]] && { f="${f#/proc/}"; echo "${f%/cmdline}"; }
  done
  return 0
}
cleanup() {
  set +e
  orchestration/slurm/local_slurm.sh down "$SLURM_DIR" "$KILL_WAIT"
  # Anything of the run that escaped Slurm's process tracking.
  for pid in $(left_behind); do kill -KILL "$pid" 2> /dev/null; done
  rm -rf "$WORK"
}
trap cleanup EXIT
trap 'exit 1' INT TERM
trap 'echo "FAILED: line $LINENO: $BASH_COMMAND exited $?"' ERR  # set -e would say nothing

SECONDS=0  # the budget below counts from here, not from an install
orchestration/slurm/local_slurm.sh up "$SLURM_DIR" "$KILL_WAIT" > /dev/null ||
  fail "Slurm did not come up"
DAEMONS="$(cat "$SLURM_DIR/slurm.pids" "$SLURM_DIR/munge.pids")"
echo "Slurm up: $(sinfo -h -N -o '%N=%T' | tr '\n' ' ')"

# Every wait below polls with tick: the whole test fails past BUDGET_S, so
# that with the teardown it stays inside ctest's TIMEOUT (which would kill
# it without the EXIT trap, leaving the daemons).
BUDGET_S=200
tick() {
  [ "$SECONDS" -lt "$BUDGET_S" ] || { show; fail "over the test's budget of $BUDGET_S s"; }
  sleep 1
}
submit() {  # submit DURATION_S [SCRIPT]: prints the job id
  sbatch --parsable --output="$WORK/job-%j.out" "orchestration/slurm/${2:-xgdrl.sbatch}" \
    --actors 2 --duration "$1" --config orchestration/configs/smoke.textproto \
    --run-dir "$RUN_DIR" --progress-period 2 --set env.max_frames=60 learner.max_updates=0
}
job_state() {  # job_state JOB: PENDING, RUNNING, CANCELLED, COMPLETED ...
  { scontrol show job "$1" 2> /dev/null || true; } | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -1
}
job_gone() { [ -z "$(squeue -h -j "$1" 2> /dev/null)" ]; }
episodes() { echo $(($(wc -l 2> /dev/null < "$RUN_DIR/episodes.csv" || echo 1) - 1)); }
learner_step() { awk '$1 == "step" { print $2 }' "$RUN_DIR/status/learner.status" 2> /dev/null || true; }
show() {  # the job's output and the run's logs, for a failure
  tail -n 30 "$WORK"/job-*.out 2> /dev/null
  tail -n 5 "$RUN_DIR"/logs/*.log 2> /dev/null
  tail -n 5 "$SLURM_DIR"/log/slurmctld.log 2> /dev/null
  return 0
}
# check_clean_end JOB STATE: the job ended in STATE, its script says both
# parts exited 0, the accounting balances, and nothing of it is left.
check_clean_end() {
  local out="$WORK/job-$1.out" state
  state="$(job_state "$1")"
  [ "$state" = "$2" ] || { show; fail "job $1 ended $state, not $2"; }
  grep -q "xgdrl.sbatch: servers exited 0, actors' step 0" "$out" ||
    { show; fail "job $1: the servers or the actors did not exit 0"; }
  grep -q "(balanced)" "$out" || { show; fail "job $1: the accounting does not balance"; }
  local left; left="$(left_behind)"
  [ -z "$left" ] || { ps -o pid,args -p "$(echo $left | tr ' ' ,)"; fail "job $1 left processes: $left"; }
  LOST="$(sed -n 's/.* = stored [0-9]* + lost \([0-9]*\), by .*/\1/p' "$out" | tail -1)"
  [ -n "$LOST" ] || { show; fail "job $1: no accounting line"; }
}
# check_budget_end JOB LOST_BEFORE: the job ended by its own budget the
# lossless way: it asked the actors to stop, they answered before the
# servers stopped, and the run's lost count (over every job) did not grow.
check_budget_end() {
  local out="$WORK/job-$1.out"
  grep -q "run_local_cluster.sh: asking the remote actors to stop" "$out" &&
    grep -q "run_local_cluster.sh: the remote actors stopped" "$out" ||
    { show; fail "job $1: the servers did not wait for the actors at the budget's end"; }
  [ "$LOST" = "$2" ] || { show; fail "job $1: $((LOST - $2)) transitions lost at the budget's end"; }
}

# --- 1. a 60 s heterogeneous job trains and answers the submit host ---------
JOB1="$(submit 60)" || fail "sbatch refused the job"
echo "job $JOB1 submitted"
ok=0
for _ in $(seq 90); do
  state="$(job_state "$JOB1")"
  case "$state" in PENDING | RUNNING) ;; *) show; fail "job $JOB1 is $state before the checks" ;; esac
  step="$(learner_step)"
  if [ "$(episodes)" -ge 10 ] && [ "${step:-0}" -gt 0 ]; then ok=1; break; fi
  tick
done
[ "$ok" = 1 ] || { show; fail "no training within 90 s (episodes $(episodes), learner step $(learner_step))"; }
OUT1="$WORK/job-$JOB1.out"
grep -q "heterogeneous job" "$OUT1" || { show; fail "not run as a heterogeneous job"; }
grep -q "security   CURVE" "$OUT1" || { show; fail "the servers are not on CURVE"; }
grep -q "^0: run_actors.sh: actors 0..1" "$OUT1" || { show; fail "the actors' step did not start actors 0..1"; }
echo "training: $(episodes) episodes, learner step $(learner_step) after $SECONDS s"

# The explainer, asked from here (outside the job) with the run's keys; an
# actor's first state reaches it with its first report.
answer=""
for _ in $(seq 20); do
  answer="$(orchestration/slurm/explain.sh "$RUN_DIR" why --actor 0 --timeout 3000 2>&1)" &&
    [[ "$answer" == *"The agent chooses action"* ]] && break
  answer=""
  tick
done
[ -n "$answer" ] || { echo "$(orchestration/slurm/explain.sh "$RUN_DIR" why --actor 0 2>&1)"; show
  fail "no answer from the explainer"; }
echo "explainer: ${answer:0:100}..."
# Its resource ledger: every process reported to it over CURVE, the actors
# from the other node's step.
CSV="$RUN_DIR/explainer/resources.csv"
ledger_complete() {
  local row
  for row in ",actor,0," ",actor,1," ",learner,0," ",replay,0,"; do
    grep -q "$row" "$CSV" 2> /dev/null || return 1
  done
}
for _ in $(seq 20); do ledger_complete && break; tick; done
ledger_complete || { show; tail -n 5 "$CSV"; fail "the explainer's ledger lacks actors or servers"; }

# --- 2. scancel: a clean stop with checkpoints ------------------------------
[ "$(job_state "$JOB1")" = RUNNING ] || { show; fail "job $JOB1 ended before scancel"; }
STEP_BEFORE="$(learner_step)" EPISODES_BEFORE="$(episodes)"
touch "$WORK/cancelled.stamp"
CANCEL_AT=$SECONDS
scancel "$JOB1"
for _ in $(seq $((KILL_WAIT + 30))); do job_gone "$JOB1" && break; tick; done
job_gone "$JOB1" || { show; fail "job $JOB1 still in the queue $((KILL_WAIT + 30)) s after scancel"; }
STOP_S=$((SECONDS - CANCEL_AT))
# Within KillWait, so by SIGTERM: no process needed Slurm's SIGKILL.
[ "$STOP_S" -lt $((KILL_WAIT - 10)) ] || { show; fail "the stop took ${STOP_S}s: close to KillWait ($KILL_WAIT s)"; }
for ckpt in learner.ckpt replay.ckpt; do
  [ "$RUN_DIR/$ckpt" -nt "$WORK/cancelled.stamp" ] || { show; fail "no $ckpt written at the stop"; }
done
check_clean_end "$JOB1" CANCELLED
# The run's first job: its lost count is the run's, and must be 0.
[ "$LOST" = 0 ] || { show; grep -A 2 " = stored [0-9]* + lost " "$OUT1"
  fail "job $JOB1: $LOST transitions lost at the plain scancel"; }
LOST1="$LOST"
echo "scancel: stopped in ${STOP_S}s, checkpoints written at learner step >= $STEP_BEFORE, $EPISODES_BEFORE+ episodes, nothing lost"

# --- 3. a resubmission resumes ----------------------------------------------
JOB2="$(submit 20)" || fail "sbatch refused the second job"
OUT2="$WORK/job-$JOB2.out"
for _ in $(seq 60); do
  grep -q '^  validation ' "$OUT2" 2> /dev/null && break  # the banner's last line
  job_gone "$JOB2" && break
  tick
done
resumed="$(grep -o 'resumed: [0-9]* episodes' "$OUT2" | grep -o '[0-9]*' || true)"
[ -n "$resumed" ] && [ "$resumed" -ge "$EPISODES_BEFORE" ] ||
  { show; fail "job $JOB2 did not resume the run (banner: '${resumed:-no resume}', $EPISODES_BEFORE episodes before)"; }
resumed_step="$(grep -o 'resumed from .* at step [0-9]*' "$RUN_DIR/logs/learner.log" | tail -1 | grep -o '[0-9]*$' || true)"
[ -n "$resumed_step" ] && [ "$resumed_step" -ge "$STEP_BEFORE" ] ||
  { show; fail "the learner did not resume from its checkpoint (step '${resumed_step:-none}', >= $STEP_BEFORE expected)"; }
# Ends by its own --duration: the servers' budget, then the actors' step.
for _ in $(seq 90); do job_gone "$JOB2" && break; tick; done
job_gone "$JOB2" || { show; fail "job $JOB2 did not end by its --duration"; }
[ "$(episodes)" -gt "$resumed" ] || { show; fail "no episodes after the resume"; }
check_clean_end "$JOB2" COMPLETED
check_budget_end "$JOB2" "$LOST1"
echo "resubmission: resumed at step $resumed_step with $resumed episodes; $(episodes) at its end"

# --- 4. the fallback: a plain job, one node per group -----------------------
EPISODES_BEFORE="$(episodes)"
JOB3="$(submit 12 xgdrl-plain.sbatch)" || fail "sbatch refused the plain job"
for _ in $(seq 60); do job_gone "$JOB3" && break; tick; done
job_gone "$JOB3" || { show; fail "the plain job $JOB3 did not end by its --duration"; }
OUT3="$WORK/job-$JOB3.out"
grep -q "(plain job)" "$OUT3" && grep -q "^  actors     2 on n2$" "$OUT3" ||
  { show; fail "job $JOB3 did not run as a plain job with the actors on its second node"; }
grep -q "(resumed: $EPISODES_BEFORE episodes so far)" "$OUT3" || { show; fail "the plain job did not resume"; }
[ "$(episodes)" -gt "$EPISODES_BEFORE" ] || { show; fail "no episodes in the plain job"; }
check_clean_end "$JOB3" COMPLETED
check_budget_end "$JOB3" "$LOST1"
echo "plain job: servers on n1, actors on n2, $(episodes) episodes at its end"

# --- 5. the batch shell's own stop: the time limit's path -------------------
# scancel --batch --signal=TERM reaches the batch shell alone, as the time
# limit's --signal=B:TERM@120 does: it stops the actors' step, then the
# servers, with checkpoints, and nothing is lost.
EPISODES_BEFORE="$(episodes)"
JOB4="$(submit 60)" || fail "sbatch refused the fourth job"
OUT4="$WORK/job-$JOB4.out"
for _ in $(seq 60); do
  [ "$(episodes)" -gt "$EPISODES_BEFORE" ] && break
  job_gone "$JOB4" && break
  tick
done
[ "$(job_state "$JOB4")" = RUNNING ] && [ "$(episodes)" -gt "$EPISODES_BEFORE" ] ||
  { show; fail "job $JOB4 did not train on"; }
touch "$WORK/signalled.stamp"
scancel --batch --signal=TERM "$JOB4"
for _ in $(seq $((KILL_WAIT + 30))); do job_gone "$JOB4" && break; tick; done
job_gone "$JOB4" || { show; fail "job $JOB4 still in the queue after its batch shell's SIGTERM"; }
for ckpt in learner.ckpt replay.ckpt; do
  [ "$RUN_DIR/$ckpt" -nt "$WORK/signalled.stamp" ] || { show; fail "job $JOB4: no $ckpt written at the stop"; }
done
check_clean_end "$JOB4" COMPLETED
grep -A 100 "xgdrl.sbatch: stopping the actors" "$OUT4" | grep -q "xgdrl.sbatch: stopping the servers" ||
  { show; fail "job $JOB4: its batch shell did not stop the actors, then the servers"; }
[ "$LOST" = "$LOST1" ] || { show; fail "job $JOB4: $((LOST - LOST1)) transitions lost at the batch shell's stop"; }
echo "batch shell's SIGTERM: actors, then servers, nothing lost"

# --- 6. Slurm down, nothing left ------------------------------------------------
orchestration/slurm/local_slurm.sh down "$SLURM_DIR" "$KILL_WAIT"
for pid in $DAEMONS; do
  kill -0 "$pid" 2> /dev/null && fail "Slurm or munge daemon $pid still running after teardown"
done
[ -z "$(left_behind)" ] || fail "processes left: $(left_behind)"
echo "Slurm down after $SECONDS s"
echo "PASSED"
