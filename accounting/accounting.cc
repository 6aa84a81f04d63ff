#include "accounting/accounting.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <sstream>
#include <tuple>

#include "accounting/actor_counters.h"
#include "common/counter_file.h"
#include "common/file_read.h"

namespace xgdrl::accounting {
namespace {

constexpr size_t kMaxStatsBytes = 64 << 20;

std::string StreamName(uint32_t actor_id, uint64_t incarnation) {
  return "actor " + std::to_string(actor_id) + " incarnation " +
         std::to_string(incarnation);
}

// a - b where a stage should never hold more than the one before it; a
// violation is a problem, and counts as 0.
uint64_t Stage(uint64_t a, uint64_t b, const std::string& what,
               const std::string& stream, proto::RunAccounting* account) {
  if (a >= b) return a - b;
  account->add_problems(stream + ": " + what + " (" + std::to_string(b) +
                        " > " + std::to_string(a) + ")");
  return 0;
}

void Add(const proto::IncarnationAccounting& i, proto::LostTransitions* lost) {
  lost->set_in_n_step_window(lost->in_n_step_window() + i.in_n_step_window());
  lost->set_buffered(lost->buffered() + i.buffered());
  lost->set_unacknowledged(lost->unacknowledged() + i.unacknowledged());
  lost->set_lost_by_replay(lost->lost_by_replay() + i.lost_by_replay());
  lost->set_total(lost->total() + i.in_n_step_window() + i.buffered() +
                  i.unacknowledged() + i.lost_by_replay());
}

}  // namespace

proto::RunAccounting Reconcile(
    const std::vector<std::vector<uint64_t>>& actor_counters,
    const proto::ReplayStats& replay) {
  proto::RunAccounting account;
  std::map<std::tuple<uint32_t, uint64_t>, uint64_t> stored_by_stream;
  for (const proto::ActorCounts& a : replay.actors()) {
    stored_by_stream[{a.actor_id(), a.incarnation()}] = a.transitions();
  }
  uint64_t stored_known = 0;
  for (const std::vector<uint64_t>& c : actor_counters) {
    if (c.size() < kNumActorCounters) {
      account.add_problems("a counter file with " + std::to_string(c.size()) +
                           " counters (" + std::to_string(kNumActorCounters) +
                           " expected)");
      continue;
    }
    proto::IncarnationAccounting* i = account.add_incarnations();
    i->set_actor_id(static_cast<uint32_t>(c[kActorId]));
    i->set_incarnation(c[kIncarnation]);
    i->set_stopped_cleanly(c[kStoppedCleanly] == 1);
    i->set_produced(c[kAgentSteps]);
    i->set_episodes(c[kEpisodes]);
    const std::string name = StreamName(i->actor_id(), i->incarnation());
    auto it = stored_by_stream.find({i->actor_id(), i->incarnation()});
    i->set_replay_knows_stream(it != stored_by_stream.end());
    const uint64_t stored = it != stored_by_stream.end() ? it->second : 0;
    if (it != stored_by_stream.end()) {
      stored_known += stored;
      stored_by_stream.erase(it);
    } else if (c[kAgentSteps] > 0) {
      account.add_problems(name + ": the replay has no count for its stream");
    }
    i->set_stored(stored);
    const uint64_t produced = c[kAgentSteps];
    const uint64_t handed = c[kStreamTransitions];
    const uint64_t sealed = c[kSealedTransitions];
    const uint64_t acked = c[kAckedTransitions];
    i->set_in_n_step_window(Stage(
        produced, handed, "more transitions than agent steps", name, &account));
    i->set_buffered(
        Stage(handed, sealed, "more sealed than made", name, &account));
    if (stored >= acked) {
      i->set_unacknowledged(Stage(sealed, stored,
                                  "the replay stored more than was sealed",
                                  name, &account));
    } else {  // acknowledged, then gone from a restarted replay
      i->set_lost_by_replay(acked - stored);
      i->set_unacknowledged(Stage(
          sealed, acked, "more acknowledged than sealed", name, &account));
    }
    Add(*i, i->stopped_cleanly() ? account.mutable_lost_at_stops()
                                 : account.mutable_lost_at_kills());
    account.set_produced(account.produced() + produced);
    account.set_stored(account.stored() + stored);
  }
  std::sort(account.mutable_incarnations()->begin(),
            account.mutable_incarnations()->end(),
            [](const proto::IncarnationAccounting& a,
               const proto::IncarnationAccounting& b) {
              return std::make_tuple(a.actor_id(), a.incarnation()) <
                     std::make_tuple(b.actor_id(), b.incarnation());
            });
  account.set_lost(account.lost_at_kills().total() +
                   account.lost_at_stops().total());
  account.set_replay_inserts(replay.inserts());
  account.set_replay_resident(replay.size());
  account.set_replay_evicted(replay.evictions());
  uint64_t other = 0;
  for (const auto& [stream, stored] : stored_by_stream) other += stored;
  account.set_inserts_from_other_streams(other);
  if (account.produced() != account.stored() + account.lost()) {
    account.add_problems("produced " + std::to_string(account.produced()) +
                         " != stored " + std::to_string(account.stored()) +
                         " + lost " + std::to_string(account.lost()));
  }
  if (replay.inserts() != replay.size() + replay.evictions()) {
    account.add_problems("replay inserts " + std::to_string(replay.inserts()) +
                         " != resident " + std::to_string(replay.size()) +
                         " + evicted " + std::to_string(replay.evictions()));
  }
  if (replay.inserts() != stored_known + other) {
    account.add_problems("replay inserts " + std::to_string(replay.inserts()) +
                         " != the streams' stored counts " +
                         std::to_string(stored_known + other) +
                         " (a stream forgotten: " +
                         std::to_string(replay.forgotten_streams()) + " were)");
  }
  account.set_balanced(account.problems_size() == 0);
  return account;
}

StatusOr<proto::RunAccounting> AccountRunDir(const std::string& run_dir) {
  const std::filesystem::path dir =
      std::filesystem::path(run_dir) / "accounting";
  XG_ASSIGN_OR_RETURN(const std::string json,
                      ReadSmallRegularFile((dir / "replay_stats.json").string(),
                                           kMaxStatsBytes));
  proto::ReplayStats replay;
  if (!google::protobuf::util::JsonStringToMessage(json, &replay).ok()) {
    return DataLossError((dir / "replay_stats.json").string() +
                         " is not ReplayStats JSON");
  }
  std::vector<std::string> files;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("actor-", 0) == 0 &&
        entry.path().extension() == ".counters") {
      files.push_back(entry.path().string());
    }
  }
  if (error) {
    return UnavailableError("cannot list " + dir.string() + ": " +
                            error.message());
  }
  std::sort(files.begin(), files.end());
  std::vector<std::vector<uint64_t>> counters;
  for (const std::string& f : files) {
    XG_ASSIGN_OR_RETURN(std::vector<uint64_t> values, ReadCounterFile(f));
    counters.push_back(std::move(values));
  }
  return Reconcile(counters, replay);
}

std::string Describe(const proto::RunAccounting& a) {
  std::ostringstream out;
  auto lost = [](const proto::LostTransitions& l) {
    return std::to_string(l.total()) + " (n-step window " +
           std::to_string(l.in_n_step_window()) + ", buffered " +
           std::to_string(l.buffered()) + ", unacknowledged " +
           std::to_string(l.unacknowledged()) + ", lost by the replay " +
           std::to_string(l.lost_by_replay()) + ")";
  };
  out << "produced " << a.produced() << " = stored " << a.stored() << " + lost "
      << a.lost() << ", by " << a.incarnations_size() << " actor incarnations ("
      << (a.balanced() ? "balanced" : "NOT balanced") << ")\n"
      << "lost at kills " << lost(a.lost_at_kills()) << "\n"
      << "lost at stops " << lost(a.lost_at_stops()) << "\n"
      << "replay inserts " << a.replay_inserts() << " = resident "
      << a.replay_resident() << " + evicted " << a.replay_evicted() << ", "
      << a.inserts_from_other_streams() << " of them from other streams";
  for (const std::string& p : a.problems()) out << "\n  " << p;
  return out.str();
}

std::string ToJson(const proto::RunAccounting& account) {
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  options.add_whitespace = true;
  (void)google::protobuf::util::MessageToJsonString(account, &json, options);
  return json;
}

}  // namespace xgdrl::accounting
