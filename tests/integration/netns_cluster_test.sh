#!/usr/bin/env bash
# Multi-host on one machine: two network namespaces joined by a veth pair,
# with addresses this test assigns. The replay, learner and explainer run in
# one (run_local_cluster.sh --actors 0 --remote-actors 2 --bind-host, which
# implies CURVE); the two actors in the other (run_actors.sh), over TCP
# between them. Checks that training proceeds (episodes logged, learner
# updates), that the resource ledger shows every process with the address it
# reported from, and that both stop cleanly, twice: SIGTERM to the cluster
# alone, and a resumed run ending by its own --duration. Either way the
# cluster asks the actors to stop first (RUN_DIR/actors.stop), run_actors.sh
# stops them and exits by itself, and then the servers stop: the accounting
# balances with no transition lost, and no process and no namespace is left.
# Bounded: about 2 to 3 minutes.
#
# Usage: tests/integration/netns_cluster_test.sh BUILD_DIR  (from the source
# root). Exit 77 (ctest: skipped) without root or without `ip netns`.
set -uo pipefail
BUILD_DIR="$(cd "${1:?usage: netns_cluster_test.sh BUILD_DIR}" && pwd)"
export XGDRL_BUILD_DIR="$BUILD_DIR"
skip() { echo "SKIPPED: $*"; exit 77; }
fail() { echo "FAILED: $*"; exit 1; }
[ "$(id -u)" = 0 ] || skip "creating network namespaces needs root"
command -v ip > /dev/null || skip "no ip(8) (iproute2)"

TAG="xg$$"
NS_S="$TAG-srv" NS_A="$TAG-act"
# A /30 of 10.0.0.0/8 from the pid, so parallel runs do not collide.
NET="10.$((100 + $$ % 100)).$(($$ / 100 % 250))"
S_ADDR="$NET.1" A_ADDR="$NET.2"
WORK="$(mktemp -d /tmp/xgdrl-netns.XXXXXX)"
RUN_DIR="$WORK/run"
CLUSTER="" ACTORS=""
cleanup() {
  [ -n "$ACTORS" ] && kill -TERM "$ACTORS" 2> /dev/null
  [ -n "$CLUSTER" ] && kill -TERM "$CLUSTER" 2> /dev/null
  wait 2> /dev/null
  # Anything still in the namespaces dies with them.
  for ns in "$NS_S" "$NS_A"; do
    for pid in $(ip netns pids "$ns" 2> /dev/null); do kill -KILL "$pid" 2> /dev/null; done
    ip netns del "$ns" 2> /dev/null
  done
  rm -rf "$WORK"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

ip netns add "$NS_S" 2> /dev/null || skip "ip netns add is not permitted here"
ip netns add "$NS_A" || fail "ip netns add $NS_A"
ip link add "$TAG-s" type veth peer name "$TAG-a" || fail "veth pair"
ip link set "$TAG-s" netns "$NS_S" && ip link set "$TAG-a" netns "$NS_A" || fail "veth into namespaces"
ip -n "$NS_S" addr add "$S_ADDR/30" dev "$TAG-s" && ip -n "$NS_A" addr add "$A_ADDR/30" dev "$TAG-a" ||
  fail "addresses"
ip -n "$NS_S" link set lo up && ip -n "$NS_S" link set "$TAG-s" up &&
  ip -n "$NS_A" link set lo up && ip -n "$NS_A" link set "$TAG-a" up || fail "links up"

# start_both DURATION_S LOG_SUFFIX: the servers in one namespace, once they
# are up the actors in the other (CLUSTER, ACTORS: their pids).
start_both() {
  local log="$WORK/cluster$2.log"
  ip netns exec "$NS_S" orchestration/run_local_cluster.sh --no-build --actors 0 --remote-actors 2 \
    --bind-host "$S_ADDR" --config orchestration/configs/smoke.textproto --run-dir "$RUN_DIR" \
    --duration "$1" --progress-period 2 --set env.max_frames=60 learner.max_updates=0 \
    > "$log" 2>&1 &
  CLUSTER=$!
  # The banner's last line comes after actors.args is written.
  for _ in $(seq 600); do
    grep -q '^  validation ' "$log" && break
    kill -0 "$CLUSTER" 2> /dev/null || break
    sleep 0.2
  done
  [ -f "$RUN_DIR/actors.args" ] || { cat "$log"; fail "the servers did not come up"; }
  grep -q "security   CURVE" "$log" || { cat "$log"; fail "no CURVE beyond loopback"; }
  grep -q "replay     tcp://$S_ADDR:" "$log" || { cat "$log"; fail "replay not on $S_ADDR"; }
  ip netns exec "$NS_A" orchestration/run_actors.sh --no-build --run-dir "$RUN_DIR" --count 2 \
    > "$WORK/actors$2.log" 2>&1 &
  ACTORS=$!
}
# exits_within PID S: PID (a child) ends within S seconds; sets RC.
exits_within() {
  local k
  for ((k = 0; k < $2 * 5; k++)); do kill -0 "$1" 2> /dev/null || break; sleep 0.2; done
  kill -0 "$1" 2> /dev/null && return 1
  wait "$1"; RC=$?
}
# check_stop LOG_SUFFIX HOW: both have exited 0 by themselves, the actors
# before the servers, which waited for them; nothing lost; nothing left.
check_stop() {
  local log="$WORK/cluster$1.log" alog="$WORK/actors$1.log"
  exits_within "$ACTORS" 60 || { cat "$log" "$alog"; fail "$2: run_actors.sh did not stop by itself"; }
  ACTORS=""
  [ "$RC" = 0 ] || { cat "$alog"; fail "$2: run_actors.sh exited $RC"; }
  grep -q "the cluster asks its actors to stop" "$alog" &&
    grep -q "run_actors.sh: actors 0..1 stopped" "$alog" ||
    { cat "$alog"; fail "$2: run_actors.sh did not stop on the cluster's request"; }
  exits_within "$CLUSTER" 150 || { cat "$log"; fail "$2: run_local_cluster.sh did not stop"; }
  CLUSTER=""
  [ "$RC" = 0 ] || { cat "$log"; fail "$2: run_local_cluster.sh exited $RC"; }
  grep -q "run_local_cluster.sh: the remote actors stopped" "$log" ||
    { cat "$log"; fail "$2: the servers did not wait for the remote actors"; }
  grep -q "(balanced)" "$log" || { cat "$log"; fail "$2: the accounting does not balance"; }
  grep -q "= stored [0-9]* + lost 0, by " "$log" || { cat "$log"; fail "$2: transitions lost at a clean stop"; }
  for ns in "$NS_S" "$NS_A"; do
    [ -z "$(ip netns pids "$ns" 2> /dev/null)" ] || fail "$2: processes left in $ns"
  done
  sed -n '/^summary /,/replay inserts/p' "$log"
}

start_both 150 ""

# Training over the veth: the learner counts the actors' episodes and
# updates; the ledger has both actors from the actors' address.
CSV="$RUN_DIR/explainer/resources.csv"
ok=0
for _ in $(seq 120); do
  episodes=$(($(wc -l < "$RUN_DIR/episodes.csv" 2> /dev/null || echo 1) - 1))
  step="$(awk '$1 == "step" {print $2}' "$RUN_DIR/status/learner.status" 2> /dev/null)"
  if [ "$episodes" -ge 20 ] && [ "${step:-0}" -gt 0 ] &&
     grep -q ",actor,0,.*,$A_ADDR\$" "$CSV" 2> /dev/null &&
     grep -q ",actor,1,.*,$A_ADDR\$" "$CSV" 2> /dev/null &&
     grep -q ",learner,0,.*,$S_ADDR\$" "$CSV" 2> /dev/null &&
     grep -q ",replay,0,.*,$S_ADDR\$" "$CSV" 2> /dev/null; then
    ok=1; break
  fi
  sleep 1
done
if [ "$ok" != 1 ]; then
  tail -5 "$WORK/cluster.log" "$WORK/actors.log" "$RUN_DIR"/logs/*.log; tail -5 "$CSV"
  fail "no training over the veth within 120 s (episodes ${episodes:-0}, learner step ${step:-none})"
fi
echo "training across namespaces: $episodes episodes, learner step $step"
grep -E ",(actor|learner|replay),0,|,actor,1," "$CSV" | awk -F, '{print $2, $3, "host", $10, "from", $11}' | sort -u

# SIGTERM to the cluster alone: it stops the actors elsewhere first.
kill -TERM "$CLUSTER"
check_stop "" "SIGTERM to the cluster"
EPISODES_BEFORE=$(($(wc -l < "$RUN_DIR/episodes.csv") - 1))

# A resumed run that ends by its own budget, as cleanly.
start_both 15 -2
grep -q "(resumed: " "$WORK/cluster-2.log" || { cat "$WORK/cluster-2.log"; fail "the second run did not resume"; }
check_stop -2 "the --duration end"
grep -q "stopping (15s elapsed)" "$WORK/cluster-2.log" ||
  { cat "$WORK/cluster-2.log"; fail "the second run did not end by its --duration"; }
episodes=$(($(wc -l < "$RUN_DIR/episodes.csv") - 1))
[ "$episodes" -gt "$EPISODES_BEFORE" ] || fail "no episodes in the resumed run"
echo "PASSED"
