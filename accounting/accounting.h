// Transition accounting: every transition an actor produced is either
// stored by the replay or lost, with where it was when its actor ended
// (proto/accounting.proto). Inputs: each actor incarnation's counter file
// (accounting/actor_counters.h), kept current on every step and so exact
// after a kill, and the replay's final ReplayStats, whose per-stream counts
// say what it stored from each incarnation (acks in flight included).
#ifndef XGDRL_ACCOUNTING_ACCOUNTING_H_
#define XGDRL_ACCOUNTING_ACCOUNTING_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "proto/accounting.pb.h"
#include "proto/wire.pb.h"

namespace xgdrl::accounting {

// Reconciles counter files (values in ActorCounter order, each at least
// kNumActorCounters long) with the replay's stats. Inconsistencies (a stage
// holding more than the one before it, a stream the replay does not know,
// inserts != resident + evicted) are reported in problems, and balanced is
// false. Never fails.
proto::RunAccounting Reconcile(
    const std::vector<std::vector<uint64_t>>& actor_counters,
    const proto::ReplayStats& replay);

// Reads RUN_DIR/accounting/actor-*.counters and
// RUN_DIR/accounting/replay_stats.json and reconciles them. NotFound
// without the stats file; DataLoss for a malformed file.
StatusOr<proto::RunAccounting> AccountRunDir(const std::string& run_dir);

// "produced P = stored S + lost L, ..." and, one per line, the losses by
// cause, the replay's counts and the problems (for a run's summary).
std::string Describe(const proto::RunAccounting& account);

// JSON of the account (proto field names).
std::string ToJson(const proto::RunAccounting& account);

}  // namespace xgdrl::accounting

#endif  // XGDRL_ACCOUNTING_ACCOUNTING_H_
