// The layout of an actor's counter file (common/counter_file.h), one per
// actor incarnation, RUN_DIR/accounting/actor-<id>.<incarnation>.counters.
// The actor keeps it current on every agent step, so after a SIGKILL it
// still says how far the actor got; accounting/accounting.h reconciles it
// with the replay's count of what it stored from that stream.
//
// Every agent step makes one transition (n-step returns: emitted up to n-1
// steps later). A transition is first buffered in the actor, then sealed
// into a chunk, sent, and acknowledged by the replay; the counters follow
// that path. kStoppedCleanly is 1 only after the actor's drain at a stop.
#ifndef XGDRL_ACCOUNTING_ACTOR_COUNTERS_H_
#define XGDRL_ACCOUNTING_ACTOR_COUNTERS_H_

#include <string>

namespace xgdrl::accounting {

enum ActorCounter : int {
  kActorId = 0,
  kIncarnation,
  kPid,
  kAgentSteps,          // transitions produced
  kStreamTransitions,   // handed to the stream (the rest wait in n-step)
  kSealedTransitions,   // in chunks (the rest are buffered)
  kAckedTransitions,    // acknowledged STORED or DUPLICATE
  kChunksLostByReplay,  // acknowledged, then missing from a restarted replay
  kEpisodes,            // finished
  kStoppedCleanly,      // 1 after the drain at a stop
  kEnvFrames,           // simulator frames stepped (frame skip included)
  kNumActorCounters
};

// "actor-<id>.<incarnation>.counters".
inline std::string ActorCounterFileName(uint32_t actor_id,
                                        uint64_t incarnation) {
  return "actor-" + std::to_string(actor_id) + "." +
         std::to_string(incarnation) + ".counters";
}

}  // namespace xgdrl::accounting

#endif  // XGDRL_ACCOUNTING_ACTOR_COUNTERS_H_
